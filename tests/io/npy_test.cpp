#include "sortlast/io/npy.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "io_test_support.hpp"

namespace sortlast {
namespace {

using test::array_of;
using test::values_of;

using test::bytes_of;
using test::read_bytes;
using test::TestDir;
using test::write_bytes;

std::vector<std::byte> from_hex(const std::string& hex) {
  std::vector<std::byte> bytes(hex.size() / 2);
  for (std::size_t i = 0; i < bytes.size(); ++i)
    bytes[i] = static_cast<std::byte>(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
  return bytes;
}

// Files exactly as numpy 1.24 writes them (np.save, or np.lib.format.write_array with a version).
// (np.arange(12, dtype=np.float32) * 0.5).reshape(2, 3, 2)
const std::string numpy_f4_232 =
    "934e554d5059010076007b276465736372273a20273c6634272c2027666f727472616e5f6f72646572273a2046616c73"
    "652c20277368617065273a2028322c20332c2032292c207d202020202020202020202020202020202020202020202020"
    "202020202020202020202020202020202020202020202020202020202020200a000000000000003f0000803f0000c03f"
    "0000004000002040000040400000604000008040000090400000a0400000b040";
// (np.arange(16, dtype=np.float64) / 8).reshape(2, 2, 4)
const std::string numpy_f8_224 =
    "934e554d5059010076007b276465736372273a20273c6638272c2027666f727472616e5f6f72646572273a2046616c73"
    "652c20277368617065273a2028322c20322c2034292c207d202020202020202020202020202020202020202020202020"
    "202020202020202020202020202020202020202020202020202020202020200a0000000000000000000000000000c03f"
    "000000000000d03f000000000000d83f000000000000e03f000000000000e43f000000000000e83f000000000000ec3f"
    "000000000000f03f000000000000f23f000000000000f43f000000000000f63f000000000000f83f000000000000fa3f"
    "000000000000fc3f000000000000fe3f";
// np.arange(15, dtype=np.uint8).reshape(3, 5)
const std::string numpy_u1_35 =
    "934e554d5059010076007b276465736372273a20277c7531272c2027666f727472616e5f6f72646572273a2046616c73"
    "652c20277368617065273a2028332c2035292c207d202020202020202020202020202020202020202020202020202020"
    "202020202020202020202020202020202020202020202020202020202020200a000102030405060708090a0b0c0d0e";
// the float32 array above, written with version=(2, 0)
const std::string numpy_f4_232_v2 =
    "934e554d50590200740000007b276465736372273a20273c6634272c2027666f727472616e5f6f72646572273a204661"
    "6c73652c20277368617065273a2028322c20332c2032292c207d20202020202020202020202020202020202020202020"
    "202020202020202020202020202020202020202020202020202020202020200a000000000000003f0000803f0000c03f"
    "0000004000002040000040400000604000008040000090400000a0400000b040";
// (np.arange(4, dtype=np.float64) - 1.5).reshape(1, 2, 2), written with version=(3, 0)
const std::string numpy_f8_122_v3 =
    "934e554d50590300740000007b276465736372273a20273c6638272c2027666f727472616e5f6f72646572273a204661"
    "6c73652c20277368617065273a2028312c20322c2032292c207d20202020202020202020202020202020202020202020"
    "202020202020202020202020202020202020202020202020202020202020200a000000000000f8bf000000000000e0bf"
    "000000000000e03f000000000000f83f";
// np.array([1, 2, 3, 4, 5], dtype=np.float64)
const std::string numpy_f8_5 =
    "934e554d5059010076007b276465736372273a20273c6638272c2027666f727472616e5f6f72646572273a2046616c73"
    "652c20277368617065273a2028352c292c207d2020202020202020202020202020202020202020202020202020202020"
    "202020202020202020202020202020202020202020202020202020202020200a000000000000f03f0000000000000040"
    "000000000000084000000000000010400000000000001440";
// np.array(2.5, dtype=np.float32)
const std::string numpy_f4_scalar =
    "934e554d5059010076007b276465736372273a20273c6634272c2027666f727472616e5f6f72646572273a2046616c73"
    "652c20277368617065273a2028292c207d20202020202020202020202020202020202020202020202020202020202020"
    "202020202020202020202020202020202020202020202020202020202020200a00002040";
// np.zeros((0, 3), dtype=np.float32)
const std::string numpy_f4_03 =
    "934e554d5059010076007b276465736372273a20273c6634272c2027666f727472616e5f6f72646572273a2046616c73"
    "652c20277368617065273a2028302c2033292c207d202020202020202020202020202020202020202020202020202020"
    "202020202020202020202020202020202020202020202020202020202020200a";

// A .npy file with the given version and header text, taken verbatim (no padding added).
std::vector<std::byte> npy_file(const std::string& header, std::size_t data_bytes, int major = 1) {
  std::string s = "\x93NUMPY";
  s.push_back(static_cast<char>(major));
  s.push_back('\0');
  const std::size_t length_bytes = major == 1 ? 2 : 4;
  for (std::size_t i = 0; i < length_bytes; ++i) s.push_back(static_cast<char>((header.size() >> (8 * i)) & 0xff));
  s += header;
  s.append(data_bytes, '\0');
  return bytes_of(s);
}

std::string dict(const std::string& descr, const std::string& shape, const std::string& order = "False") {
  return "{'descr': '" + descr + "', 'fortran_order': " + order + ", 'shape': " + shape + ", }\n";
}

// The message parse_npy throws for `bytes` under the name "bad.npy", or "" if it does not throw.
std::string parse_error(const std::vector<std::byte>& bytes) {
  try {
    parse_npy(bytes, "bad.npy");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_REFUSED(bytes, problem)                                        \
  do {                                                                        \
    const std::string message_ = parse_error(bytes);                          \
    EXPECT_EQ(message_.rfind("bad.npy: ", 0), 0u) << "message: " << message_; \
    EXPECT_NE(message_.find(problem), std::string::npos) << "message: " << message_; \
    EXPECT_EQ(message_.find('\n'), std::string::npos) << "message: " << message_; \
  } while (0)

TEST(NpyRead, Float32FileFromNumPy) {
  const NpyArray a = parse_npy(from_hex(numpy_f4_232), "f4.npy");
  EXPECT_EQ(a.type, NpyType::float32);
  EXPECT_EQ(a.shape, (std::vector<std::int64_t>{2, 3, 2}));
  std::vector<float> expected;
  for (int i = 0; i < 12; ++i) expected.push_back(0.5f * static_cast<float>(i));
  EXPECT_EQ(values_of<float>(a), expected);
}

TEST(NpyRead, Float64FileFromNumPy) {
  const NpyArray a = parse_npy(from_hex(numpy_f8_224), "f8.npy");
  EXPECT_EQ(a.type, NpyType::float64);
  EXPECT_EQ(a.shape, (std::vector<std::int64_t>{2, 2, 4}));
  std::vector<double> expected;
  for (int i = 0; i < 16; ++i) expected.push_back(i / 8.0);
  EXPECT_EQ(values_of<double>(a), expected);
}

TEST(NpyRead, Uint8FileFromNumPy) {
  const NpyArray a = parse_npy(from_hex(numpy_u1_35), "u1.npy");
  EXPECT_EQ(a.type, NpyType::uint8);
  EXPECT_EQ(a.shape, (std::vector<std::int64_t>{3, 5}));
  std::vector<std::uint8_t> expected;
  for (std::uint8_t i = 0; i < 15; ++i) expected.push_back(i);
  EXPECT_EQ(values_of<std::uint8_t>(a), expected);
}

TEST(NpyRead, Version2And3FilesFromNumPy) {
  const NpyArray v1 = parse_npy(from_hex(numpy_f4_232), "v1.npy");
  const NpyArray v2 = parse_npy(from_hex(numpy_f4_232_v2), "v2.npy");
  EXPECT_EQ(v2.type, v1.type);
  EXPECT_EQ(v2.shape, v1.shape);
  EXPECT_EQ(v2.data, v1.data);

  const NpyArray v3 = parse_npy(from_hex(numpy_f8_122_v3), "v3.npy");
  EXPECT_EQ(v3.type, NpyType::float64);
  EXPECT_EQ(v3.shape, (std::vector<std::int64_t>{1, 2, 2}));
  EXPECT_EQ(values_of<double>(v3), (std::vector<double>{-1.5, -0.5, 0.5, 1.5}));
}

TEST(NpyRead, OneDimensionalScalarAndEmptyFilesFromNumPy) {
  const NpyArray line = parse_npy(from_hex(numpy_f8_5), "line.npy");
  EXPECT_EQ(line.shape, (std::vector<std::int64_t>{5}));
  EXPECT_EQ(values_of<double>(line), (std::vector<double>{1, 2, 3, 4, 5}));

  const NpyArray scalar = parse_npy(from_hex(numpy_f4_scalar), "scalar.npy");
  EXPECT_TRUE(scalar.shape.empty());
  EXPECT_EQ(values_of<float>(scalar), (std::vector<float>{2.5f}));

  const NpyArray empty = parse_npy(from_hex(numpy_f4_03), "empty.npy");
  EXPECT_EQ(empty.shape, (std::vector<std::int64_t>{0, 3}));
  EXPECT_TRUE(empty.data.empty());
}

TEST(NpyWrite, BytesAreThoseNumPyWrites) {
  for (const std::string* hex : {&numpy_f4_232, &numpy_f8_224, &numpy_u1_35, &numpy_f8_5, &numpy_f4_scalar,
                                 &numpy_f4_03}) {
    const std::vector<std::byte> file = from_hex(*hex);
    EXPECT_EQ(encode_npy(parse_npy(file, "numpy.npy")), file) << *hex;
  }
}

TEST(NpyRead, OtherSpellingsNumPyAccepts) {
  const std::vector<std::pair<std::string, NpyType>> cases = {
      {"{'descr': '=f4', 'fortran_order': False, 'shape': (2,)}", NpyType::float32},
      {"{'descr': 'f8', 'fortran_order': False, 'shape': (2,), }", NpyType::float64},
      {"{\"descr\": \"<u1\", \"fortran_order\": False, \"shape\": (2,)}", NpyType::uint8},
      {"{'shape':(2L,),'fortran_order':False,'descr':'u1'}        \n", NpyType::uint8},  // Python 2 numpy
      {"{'descr': '>u1', 'fortran_order': False, 'shape': ( 2 , ) }\n", NpyType::uint8},
  };
  for (const auto& [header, type] : cases) {
    const std::size_t bytes = 2 * npy_type_size(type);
    const NpyArray a = parse_npy(npy_file(header, bytes), "ok.npy");
    EXPECT_EQ(a.type, type) << header;
    EXPECT_EQ(a.shape, (std::vector<std::int64_t>{2})) << header;
    EXPECT_EQ(a.data.size(), bytes) << header;
  }
  // An old numpy aligned the header to 16 bytes and did not leave room to grow.
  const NpyArray old = parse_npy(npy_file(dict("<f8", "(1, 1)") + "    ", 8, 1), "old.npy");
  EXPECT_EQ(old.shape, (std::vector<std::int64_t>{1, 1}));
  // Version 2.0 with a header of any length.
  EXPECT_EQ(parse_npy(npy_file(dict("<f4", "(3,)"), 12, 2), "v2.npy").shape, (std::vector<std::int64_t>{3}));
}

TEST(NpyRoundTrip, EveryTypeAndShapeThroughAFile) {
  TestDir dir;
  std::mt19937 random(7);
  const std::vector<std::vector<std::int64_t>> shapes = {{}, {0}, {5}, {0, 3}, {7, 3, 2}, {4, 5, 4}, {2, 1, 3, 2}};
  for (const NpyType type : {NpyType::float32, NpyType::float64, NpyType::uint8}) {
    for (const auto& shape : shapes) {
      NpyArray a;
      a.type = type;
      a.shape = shape;
      a.data.resize(static_cast<std::size_t>(npy_element_count(shape)) * npy_type_size(type));
      for (auto& b : a.data) b = static_cast<std::byte>(random());
      const auto path = dir / "round.npy";
      write_npy(path, a);
      const NpyArray back = read_npy(path);
      EXPECT_EQ(back.type, type);
      EXPECT_EQ(back.shape, shape);
      EXPECT_EQ(back.data, a.data);
      const std::vector<std::byte> file = read_bytes(path);
      EXPECT_EQ(file, encode_npy(a));
      EXPECT_EQ(file[6], std::byte{1});  // short headers use version 1.0
      const std::size_t header_end =
          10 + (std::to_integer<std::size_t>(file[8]) | std::to_integer<std::size_t>(file[9]) << 8);
      EXPECT_EQ(header_end % 64, 0u);  // data aligned as numpy aligns it
      EXPECT_EQ(file[header_end - 1], std::byte{'\n'});
    }
  }
  EXPECT_EQ(dir.entries(), std::set<std::string>{"round.npy"});
}

TEST(NpyRoundTrip, ValuesSurviveExactly) {
  TestDir dir;
  const std::vector<double> values = {0.0, -0.0, 1.0 / 3.0, 1e-300, -1e300, 5e-324, 0.1};
  write_npy(dir / "d.npy", array_of(NpyType::float64, {7}, values));
  EXPECT_EQ(values_of<double>(read_npy(dir / "d.npy")), values);
  const std::vector<float> floats = {0.0f, 1.0f / 3.0f, 3.4e38f, -1e-45f};
  write_npy(dir / "f.npy", array_of(NpyType::float32, {2, 2}, floats));
  EXPECT_EQ(values_of<float>(read_npy(dir / "f.npy")), floats);
}

TEST(NpyWrite, InconsistentArrayIsRefusedAndLeavesNoFile) {
  TestDir dir;
  const NpyArray short_data = array_of(NpyType::float32, {16, 16, 4}, std::vector<float>(250));
  try {
    write_npy(dir / "out.npy", short_data);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "out.npy").string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("data holds 1000 bytes but shape (16, 16, 4) of float32 needs 4096"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(write_npy(dir / "neg.npy", array_of(NpyType::uint8, {-1}, std::vector<std::uint8_t>{})),
               std::runtime_error);
  EXPECT_THROW(encode_npy(short_data), std::invalid_argument);
  EXPECT_TRUE(dir.entries().empty());
}

TEST(NpyWrite, MissingDirectoryIsAnErrorNamingThePath) {
  TestDir dir;
  const auto path = dir / "missing" / "out.npy";
  try {
    write_npy(path, array_of(NpyType::float64, {1}, std::vector<double>{1.0}));
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(dir.entries().empty());
}

TEST(NpyRead, DataOfTheWrongLengthIsRefused) {
  const std::string header = dict("<f4", "(16, 16, 4)");
  EXPECT_EQ(parse_error(npy_file(header, 1000)),
            "bad.npy: data holds 1000 bytes but shape (16, 16, 4) of float32 needs 4096");
  EXPECT_REFUSED(npy_file(header, 4097), "data holds 4097 bytes but shape (16, 16, 4) of float32 needs 4096");
  EXPECT_REFUSED(npy_file(header, 0), "data holds 0 bytes");
  EXPECT_REFUSED(npy_file(dict("<f8", "()"), 4), "data holds 4 bytes but shape () of float64 needs 8");
  EXPECT_REFUSED(npy_file(dict("|u1", "(0, 5)"), 1), "needs 0");
}

TEST(NpyRead, BadPreambleIsRefused) {
  EXPECT_REFUSED(std::vector<std::byte>{}, "not a .npy file");
  EXPECT_REFUSED(bytes_of("PK\x03\x04 this is a zip file"), "not a .npy file");
  EXPECT_REFUSED(bytes_of("\x93NUMPZ\x01\x00\x10\x00"), "not a .npy file");
  EXPECT_REFUSED(bytes_of("\x93NUMPY\x01"), "ends inside the .npy preamble");
  EXPECT_REFUSED(bytes_of(std::string("\x93NUMPY\x01\x00\x10", 9)), "ends inside the .npy preamble");
  EXPECT_REFUSED(bytes_of(std::string("\x93NUMPY\x02\x00\x10\x00\x00", 11)), "ends inside the .npy preamble");
  std::vector<std::byte> v4 = npy_file(dict("<f4", "(1,)"), 4);
  v4[6] = std::byte{4};
  EXPECT_REFUSED(v4, "unsupported .npy format version 4.0");
  std::vector<std::byte> v11 = npy_file(dict("<f4", "(1,)"), 4);
  v11[7] = std::byte{1};
  EXPECT_REFUSED(v11, "unsupported .npy format version 1.1");
  std::vector<std::byte> v0 = npy_file(dict("<f4", "(1,)"), 4);
  v0[6] = std::byte{0};
  EXPECT_REFUSED(v0, "unsupported .npy format version 0.0");
}

TEST(NpyRead, HeaderLengthBeyondTheFileIsRefused) {
  std::vector<std::byte> file = npy_file(dict("<f4", "(1,)"), 4);
  file[8] = std::byte{0xff};
  file[9] = std::byte{0xff};
  EXPECT_REFUSED(file, "header length 65535 exceeds the");
  std::vector<std::byte> v2 = npy_file(dict("<f4", "(1,)"), 4, 2);
  v2[11] = std::byte{0xff};
  EXPECT_REFUSED(v2, "header length 42");
}

TEST(NpyRead, UnsupportedDtypesAreRefused) {
  EXPECT_REFUSED(npy_file(dict(">f8", "(1,)"), 8), "big-endian dtype '>f8'");
  EXPECT_REFUSED(npy_file(dict(">f4", "(1,)"), 4), "big-endian");
  EXPECT_REFUSED(npy_file(dict("|O", "(1,)"), 8), "object arrays");
  EXPECT_REFUSED(npy_file(dict("O", "(1,)"), 8), "object arrays");
  EXPECT_REFUSED(npy_file(dict("<i4", "(1,)"), 4), "unsupported dtype '<i4'");
  EXPECT_REFUSED(npy_file(dict("<f2", "(1,)"), 2), "unsupported dtype");
  EXPECT_REFUSED(npy_file(dict("<c16", "(1,)"), 16), "unsupported dtype");
  EXPECT_REFUSED(npy_file(dict("", "(1,)"), 4), "unsupported dtype ''");
  EXPECT_REFUSED(npy_file(dict("|f4", "(1,)"), 4), "no byte order");
  EXPECT_REFUSED(npy_file("{'descr': [('x', '<f4')], 'fortran_order': False, 'shape': (1,), }\n", 4),
                 "structured dtypes");
  EXPECT_REFUSED(npy_file("{'descr': 4, 'fortran_order': False, 'shape': (1,), }\n", 4), "'descr' must be a string");
}

TEST(NpyRead, FortranOrderIsRefused) {
  EXPECT_REFUSED(npy_file(dict("<f4", "(2, 2)", "True"), 16), "fortran_order True");
  EXPECT_REFUSED(npy_file(dict("<f4", "(2, 2)", "0"), 16), "'fortran_order' must be True or False");
  EXPECT_REFUSED(npy_file(dict("<f4", "(2, 2)", "Falsey"), 16), "'fortran_order' must be True or False");
}

TEST(NpyRead, BadKeysAreRefused) {
  EXPECT_REFUSED(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), 'extra': 1}\n", 4),
                 "unknown key 'extra'");
  EXPECT_REFUSED(npy_file("{'descr': '<f4', 'fortran_order': False}\n", 4), "missing key 'shape'");
  EXPECT_REFUSED(npy_file("{'shape': (1,), 'fortran_order': False}\n", 4), "missing key 'descr'");
  EXPECT_REFUSED(npy_file("{'descr': '<f4', 'shape': (1,)}\n", 4), "missing key 'fortran_order'");
  EXPECT_REFUSED(npy_file("{}\n", 4), "missing key");
  EXPECT_REFUSED(npy_file("{'descr': '<f4', 'descr': '<f8', 'fortran_order': False, 'shape': (1,)}\n", 4),
                 "key 'descr' appears twice");
  EXPECT_REFUSED(npy_file("{descr: '<f4', 'fortran_order': False, 'shape': (1,)}\n", 4), "expected a quoted key");
}

TEST(NpyRead, BadShapesAreRefused) {
  EXPECT_REFUSED(npy_file(dict("<f4", "(-1,)"), 4), "negative dimension -1");
  EXPECT_REFUSED(npy_file(dict("<f4", "(4, -16)"), 4), "negative dimension -16");
  EXPECT_REFUSED(npy_file(dict("<f4", "(1099511627776, 1099511627776)"), 4), "64 bits");
  EXPECT_REFUSED(npy_file(dict("<f8", "(1152921504606846976,)"), 4), "64 bits");  // 2^60 elements of 8 bytes
  EXPECT_REFUSED(npy_file(dict("<f4", "(99999999999999999999,)"), 4), "does not fit in 64 bits");
  EXPECT_REFUSED(npy_file(dict("<f4", "(4)"), 16), "is not a tuple");
  EXPECT_REFUSED(npy_file(dict("<f4", "[4]"), 16), "'shape' must be a tuple");
  EXPECT_REFUSED(npy_file(dict("<f4", "4"), 16), "'shape' must be a tuple");
  EXPECT_REFUSED(npy_file(dict("<f4", "(2.0,)"), 8), "expected an integer in 'shape', found '2.0'");
  EXPECT_REFUSED(npy_file(dict("<f4", "(2e1,)"), 80), "expected an integer");
  EXPECT_REFUSED(npy_file(dict("<f4", "(x,)"), 8), "expected a non-negative integer");
  EXPECT_REFUSED(npy_file(dict("<f4", "(2 2)"), 16), "expected ',' or ')'");
  EXPECT_REFUSED(npy_file(dict("<f4", "(2,,2)"), 16), "expected a non-negative integer");
  EXPECT_REFUSED(npy_file(dict("<f4", "(,)"), 4), "expected a non-negative integer");
  EXPECT_REFUSED(npy_file(dict("<f4", "(02,)"), 8), "leading zeros");
  EXPECT_REFUSED(npy_file(dict("<f4", "(2,"), 8), "expected a non-negative integer");
  std::string many = "(";
  for (int i = 0; i < 65; ++i) many += "1, ";
  EXPECT_REFUSED(npy_file(dict("<f4", many + ")"), 4), "more than 64 dimensions");
}

TEST(NpyRead, MalformedHeadersAreRefused) {
  EXPECT_REFUSED(npy_file("", 0), "expected '{'");
  EXPECT_REFUSED(npy_file("   \n", 0), "expected '{'");
  EXPECT_REFUSED(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (1,)", 4), "expected ',' or '}'");
  EXPECT_REFUSED(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (1,)} x\n", 4), "unexpected text");
  EXPECT_REFUSED(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (1,)}}", 4), "unexpected text");
  EXPECT_REFUSED(npy_file("{'descr' '<f4', 'fortran_order': False, 'shape': (1,)}\n", 4), "expected ':'");
  EXPECT_REFUSED(npy_file("{'descr': '<f4, 'fortran_order': False, 'shape': (1,)}\n", 4), "");
  EXPECT_REFUSED(npy_file("{'descr': '<f4", 4), "unterminated string");
  EXPECT_REFUSED(npy_file("{'descr': '<f\\x34', 'fortran_order': False, 'shape': (1,)}\n", 4), "escape");
  EXPECT_REFUSED(npy_file("{,}\n", 4), "expected a quoted key");
  EXPECT_REFUSED(npy_file("{'descr': '<f4' 'fortran_order': False, 'shape': (1,)}\n", 4), "expected ',' or '}'");
  EXPECT_REFUSED(npy_file(std::string("{'descr': '<f4', 'fortran_order': False, 'shape': (1,)}") + '\0', 4),
                 "byte 0x00");
  EXPECT_REFUSED(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (1,)} \xc3\xa9\n", 4, 3), "byte 0xc3");
}

TEST(NpyRead, UnreadableFilesNameThePath) {
  TestDir dir;
  const auto missing = dir / "image_3.npy";
  try {
    read_npy(missing);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), missing.string() + ": cannot open: No such file or directory");
  }
  try {
    read_npy(dir.path());
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), dir.path().string() + ": cannot read: is a directory");
  }
  write_bytes(dir / "short.npy", npy_file(dict("<f4", "(16, 16, 4)"), 1000));
  try {
    read_npy(dir / "short.npy");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "short.npy").string() + ": data holds 1000 bytes but shape (16, 16, 4) of float32 needs 4096");
  }
}

// Every prefix and many corruptions of a valid file are either parsed or refused with
// std::runtime_error; run under AddressSanitizer this also shows nothing is read out of bounds.
TEST(NpyRead, TruncatedAndCorruptedFilesNeverEscapeTheBuffer) {
  const std::vector<std::byte> good = from_hex(numpy_f8_224);
  for (std::size_t n = 0; n < good.size(); ++n) {
    const std::vector<std::byte> prefix(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_NE(parse_error(prefix), "") << n;
  }
  std::mt19937 random(1);
  for (int trial = 0; trial < 20000; ++trial) {
    std::vector<std::byte> bad = good;
    const int flips = 1 + static_cast<int>(random() % 4);
    for (int f = 0; f < flips; ++f) {
      const std::size_t at = random() % (trial % 2 ? 140 : bad.size());
      bad[at] = static_cast<std::byte>(random());
    }
    try {
      const NpyArray a = parse_npy(bad, "fuzz.npy");
      EXPECT_EQ(static_cast<std::int64_t>(a.data.size()),
                npy_element_count(a.shape) * static_cast<std::int64_t>(npy_type_size(a.type)));
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("fuzz.npy: ", 0), 0u) << e.what();
    }
  }
}

TEST(Npy, Helpers) {
  EXPECT_EQ(npy_shape_string(std::vector<std::int64_t>{}), "()");
  EXPECT_EQ(npy_shape_string(std::vector<std::int64_t>{5}), "(5,)");
  EXPECT_EQ(npy_shape_string(std::vector<std::int64_t>{16, 16, 4}), "(16, 16, 4)");
  EXPECT_EQ(npy_element_count(std::vector<std::int64_t>{}), 1);
  EXPECT_EQ(npy_element_count(std::vector<std::int64_t>{3, 0, -1}), -1);
  EXPECT_EQ(npy_element_count(std::vector<std::int64_t>{1LL << 40, 1LL << 40}), -1);
  EXPECT_EQ(npy_element_count(std::vector<std::int64_t>{1LL << 40, 0, 1LL << 40}), 0);
  EXPECT_EQ(npy_type_size(NpyType::float32), 4u);
  EXPECT_EQ(npy_type_name(NpyType::uint8), "uint8");
}

}  // namespace
}  // namespace sortlast
