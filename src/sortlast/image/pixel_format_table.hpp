// The one list of pixel formats. Each row is X(name, Type): `name` as users type it and as the
// enumerators of sortlast::PixelFormat, sortlast::api::PixelFormat and (upper-cased, SL_ before
// it) sl_format are spelt; `Type` the pixel struct of image/pixel.hpp. The row's position is the
// enumerator's value in all three enums. A new format is a row here, its struct, and one line in
// each public header (whose enums the API sources check against this list).
#pragma once

#define SORTLAST_PIXEL_FORMATS(X) \
  X(rgba32, RGBA32)               \
  X(ga64, GA64)                   \
  X(ga32, GA32)                   \
  X(rgba8, RGBA8)                 \
  X(rgbaz32, RGBAZ32)
