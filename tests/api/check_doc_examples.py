"""Every code block of a document that follows a line "<!-- file: PATH -->" must be the file
ROOT/PATH exactly, so the document's examples are the ones the tests compile and run.

    check_doc_examples.py DOC ROOT [AT_LEAST]   (AT_LEAST marked blocks, default 1)
"""
import pathlib
import re
import sys

doc, root = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
at_least = int(sys.argv[3]) if len(sys.argv) > 3 else 1
text = doc.read_text()
blocks = re.findall(r"^<!-- file: (\S+) -->\n```[a-z]*\n(.*?)^```$", text, flags=re.M | re.S)
bad = [path for path, block in blocks if (root / path).read_text() != block]
if bad or len(blocks) < at_least:
    print(f"{doc}: {len(blocks)} marked examples; differing from their files: {', '.join(bad) or 'none'}")
    sys.exit(1)
print(f"{doc}: {len(blocks)} examples match their files")
