// Deliberate failures for testing that a failing rank ends the whole job cleanly.
// SORTLAST_FAULT=RANK:STAGE[:MODE] makes rank RANK fail when it reaches compositing stage STAGE
// (1-based): MODE `exit` (the default) ends the process at once, `throw` raises an exception.
#pragma once

namespace sortlast {

// Fails as SORTLAST_FAULT asks when `rank` reaches `stage`; otherwise does nothing.
void inject_fault_if_asked(int rank, int stage);

}  // namespace sortlast
