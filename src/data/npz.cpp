#include "pldm/data/npz.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>
#include <zip.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <sstream>

namespace pldm
{
namespace data
{
namespace
{
const char kMagic[] = "\x93NUMPY";

std::string descrOf(const NpyArray& a)
{
  switch (a.dtype)
  {
    case DType::kUInt8:
      return "|u1";
    case DType::kBool:
      return "|b1";
    case DType::kInt32:
      return "<i4";
    case DType::kInt64:
      return "<i8";
    case DType::kFloat32:
      return "<f4";
    case DType::kFloat64:
      return "<f8";
    case DType::kUnicode:
      return fmt::format("<U{}", a.itemsize / 4);
  }
  return "?";
}

/// An integer of a .npy header (a dimension, a string length). std::stoll's own exceptions would escape the
/// DataError contract; trailing characters are ignored as before (Python 2 numpy wrote `3L`).
long long headerInt(const std::string& s, const std::string& what, const std::string& h)
{
  try
  {
    return std::stoll(s);
  }
  catch (const std::exception&)
  {
    throw DataError(fmt::format("{}: malformed .npy header (bad integer '{}'): {}", what, s, h));
  }
}

void parseDescr(const std::string& d, NpyArray& a, const std::string& what)
{
  if (d.size() < 3)
    throw DataError(fmt::format("{}: unsupported dtype '{}'", what, d));
  const char order = d[0];
  const std::string t = d.substr(1);
  if (order == '>' && t != "u1" && t != "b1" && t != "i1")
    throw DataError(fmt::format("{}: big-endian dtype '{}' is not supported", what, d));
  if (t == "u1")
    a.dtype = DType::kUInt8, a.itemsize = 1;
  else if (t == "b1")
    a.dtype = DType::kBool, a.itemsize = 1;
  else if (t == "i4")
    a.dtype = DType::kInt32, a.itemsize = 4;
  else if (t == "i8")
    a.dtype = DType::kInt64, a.itemsize = 8;
  else if (t == "f4")
    a.dtype = DType::kFloat32, a.itemsize = 4;
  else if (t == "f8")
    a.dtype = DType::kFloat64, a.itemsize = 8;
  else if (t[0] == 'U')
  {
    a.dtype = DType::kUnicode;
    const long long chars = headerInt(t.substr(1), what, d);
    if (chars < 1 || chars > (1LL << 30))
      throw DataError(fmt::format("{}: unsupported string length in dtype '{}'", what, d));
    a.itemsize = 4 * chars;
  }
  else
    throw DataError(fmt::format("{}: unsupported dtype '{}'", what, d));
}

/// Extracts the value text of `'key':` in a numpy header dict.
std::string headerField(const std::string& h, const std::string& key, const std::string& what)
{
  const std::string k = "'" + key + "'";
  const auto pos = h.find(k);
  if (pos == std::string::npos)
    throw DataError(fmt::format("{}: malformed .npy header (no {}): {}", what, key, h));
  auto p = h.find(':', pos + k.size());
  if (p == std::string::npos)
    throw DataError(fmt::format("{}: malformed .npy header: {}", what, h));
  ++p;
  while (p < h.size() && h[p] == ' ')
    ++p;
  size_t end;
  if (h[p] == '(')
    end = h.find(')', p) + 1;
  else if (h[p] == '\'')
    end = h.find('\'', p + 1) + 1;
  else
    end = h.find_first_of(",}", p);
  if (end == std::string::npos || end == 0)
    throw DataError(fmt::format("{}: malformed .npy header: {}", what, h));
  return h.substr(p, end - p);
}

void fsyncPath(const std::string& path)
{
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd >= 0)
  {
    ::fsync(fd);
    ::close(fd);
  }
}
}  // namespace

int64_t NpyArray::numel() const
{
  int64_t n = 1;
  for (auto s : shape)
    n *= s;
  return n;
}

template <typename T>
static void convertAll(const NpyArray& a, T* out)
{
  const int64_t n = a.numel();
  const uint8_t* b = a.bytes.data();
  for (int64_t i = 0; i < n; ++i)
  {
    switch (a.dtype)
    {
      case DType::kUInt8:
      case DType::kBool:
        out[i] = static_cast<T>(b[i]);
        break;
      case DType::kInt32: {
        int32_t v;
        std::memcpy(&v, b + 4 * i, 4);
        out[i] = static_cast<T>(v);
        break;
      }
      case DType::kInt64: {
        int64_t v;
        std::memcpy(&v, b + 8 * i, 8);
        out[i] = static_cast<T>(v);
        break;
      }
      case DType::kFloat32: {
        float v;
        std::memcpy(&v, b + 4 * i, 4);
        out[i] = static_cast<T>(v);
        break;
      }
      case DType::kFloat64: {
        double v;
        std::memcpy(&v, b + 8 * i, 8);
        out[i] = static_cast<T>(v);
        break;
      }
      case DType::kUnicode:
        throw DataError("cannot convert a string array to numbers");
    }
  }
}

std::vector<float> NpyArray::toFloat() const
{
  std::vector<float> out(static_cast<size_t>(numel()));
  convertAll(*this, out.data());
  return out;
}

std::vector<double> NpyArray::toDouble() const
{
  std::vector<double> out(static_cast<size_t>(numel()));
  convertAll(*this, out.data());
  return out;
}

NpyArray NpyArray::fromFloat(const std::vector<float>& v, std::vector<int64_t> shape)
{
  NpyArray a;
  a.dtype = DType::kFloat32;
  a.itemsize = 4;
  a.shape = std::move(shape);
  a.bytes.resize(v.size() * 4);
  if (!v.empty())  // memcpy from an empty vector's null data() is undefined behaviour
    std::memcpy(a.bytes.data(), v.data(), a.bytes.size());
  return a;
}

NpyArray NpyArray::fromUInt8(const std::vector<uint8_t>& v, std::vector<int64_t> shape)
{
  NpyArray a;
  a.dtype = DType::kUInt8;
  a.itemsize = 1;
  a.shape = std::move(shape);
  a.bytes = v;
  return a;
}

NpyArray NpyArray::fromString(const std::string& ascii)
{
  NpyArray a;
  a.dtype = DType::kUnicode;
  a.itemsize = 4 * static_cast<int64_t>(std::max<size_t>(1, ascii.size()));
  a.bytes.assign(static_cast<size_t>(a.itemsize), 0);
  for (size_t i = 0; i < ascii.size(); ++i)
    a.bytes[4 * i] = static_cast<uint8_t>(ascii[i]);
  return a;
}

std::string NpyArray::toString() const
{
  if (dtype != DType::kUnicode)
    throw DataError("array is not a string");
  std::string s;
  for (size_t i = 0; i + 3 < bytes.size(); i += 4)
  {
    uint32_t c = bytes[i] | (bytes[i + 1] << 8) | (bytes[i + 2] << 16) | (static_cast<uint32_t>(bytes[i + 3]) << 24);
    if (c == 0)
      break;
    s.push_back(c < 128 ? static_cast<char>(c) : '?');
  }
  return s;
}

std::vector<uint8_t> encodeNpy(const NpyArray& a)
{
  std::string shape = "(";
  for (size_t i = 0; i < a.shape.size(); ++i)
    shape += std::to_string(a.shape[i]) + (a.shape.size() == 1 ? "," : (i + 1 < a.shape.size() ? ", " : ""));
  shape += ")";
  std::string header = fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}", descrOf(a), shape);
  // magic(6) + version(2) + len(2) + header + '\n' must be a multiple of 64.
  const size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header.push_back('\n');
  std::vector<uint8_t> out(10 + header.size() + a.bytes.size());
  std::memcpy(out.data(), kMagic, 6);
  out[6] = 1;  // format version 1.0
  out[7] = 0;
  out[8] = static_cast<uint8_t>(header.size() & 0xff);
  out[9] = static_cast<uint8_t>(header.size() >> 8);
  std::memcpy(out.data() + 10, header.data(), header.size());
  if (!a.bytes.empty())
    std::memcpy(out.data() + 10 + header.size(), a.bytes.data(), a.bytes.size());
  return out;
}

NpyArray decodeNpy(const uint8_t* data, size_t size, const std::string& what)
{
  if (size < 10 || std::memcmp(data, kMagic, 6) != 0)
    throw DataError(fmt::format("{}: not a .npy array (bad magic)", what));
  const int major = data[6];
  size_t hlen, off;
  if (major == 1)
  {
    hlen = data[8] | (data[9] << 8);
    off = 10;
  }
  else if (major == 2 || major == 3)
  {
    if (size < 12)
      throw DataError(fmt::format("{}: truncated .npy header", what));
    hlen = data[8] | (data[9] << 8) | (data[10] << 16) | (static_cast<size_t>(data[11]) << 24);
    off = 12;
  }
  else
    throw DataError(fmt::format("{}: unsupported .npy version {}", what, major));
  if (off + hlen > size)
    throw DataError(fmt::format("{}: truncated .npy header", what));
  const std::string h(reinterpret_cast<const char*>(data + off), hlen);
  NpyArray a;
  std::string descr = headerField(h, "descr", what);
  if (descr.size() < 2 || descr.front() != '\'')
    throw DataError(fmt::format("{}: unsupported (structured) dtype {}", what, descr));
  parseDescr(descr.substr(1, descr.size() - 2), a, what);
  if (headerField(h, "fortran_order", what) != "False")
    throw DataError(fmt::format("{}: Fortran-ordered arrays are not supported", what));
  std::string shape = headerField(h, "shape", what);
  if (shape.size() < 2 || shape.front() != '(' || shape.back() != ')')
    throw DataError(fmt::format("{}: malformed .npy header (shape is not a tuple): {}", what, h));
  shape = shape.substr(1, shape.size() - 2);
  std::stringstream ss(shape);
  std::string tok;
  while (std::getline(ss, tok, ','))
  {
    const auto b = tok.find_first_not_of(' ');
    if (b == std::string::npos)
      continue;
    const long long v = headerInt(tok.substr(b), what, h);
    if (v < 0)
      throw DataError(fmt::format("{}: negative dimension in shape ({})", what, shape));
    a.shape.push_back(v);
  }
  // The element count and byte size without overflow (a huge shape must not wrap around to the data's size).
  int64_t nbytes = a.itemsize;
  for (int64_t d : a.shape)
    if (__builtin_mul_overflow(nbytes, d, &nbytes))
      throw DataError(fmt::format("{}: shape ({}) is too large", what, shape));
  if (static_cast<uint64_t>(nbytes) != size - off - hlen)
    throw DataError(fmt::format("{}: holds {} data bytes but its shape ({}) needs {} (truncated or corrupt)", what,
                                size - off - hlen, shape, nbytes));
  a.bytes.assign(data + off + hlen, data + size);
  return a;
}

NpzReader::NpzReader(const std::string& path) : path_(path)
{
  if (!std::filesystem::exists(path))
    throw DataError(fmt::format("{}: no such file", path));
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &err);
  if (!z)
  {
    zip_error_t ze;
    zip_error_init_with_code(&ze, err);
    const std::string msg = zip_error_strerror(&ze);
    zip_error_fini(&ze);
    throw DataError(fmt::format("{}: not a readable .npz (zip) archive: {} (truncated or corrupt?)", path, msg));
  }
  zip_ = z;
}

NpzReader::~NpzReader()
{
  if (zip_)
    zip_discard(static_cast<zip_t*>(zip_));
}

std::vector<std::string> NpzReader::names() const
{
  std::vector<std::string> out;
  zip_t* z = static_cast<zip_t*>(zip_);
  const zip_int64_t n = zip_get_num_entries(z, 0);
  for (zip_int64_t i = 0; i < n; ++i)
  {
    std::string name = zip_get_name(z, static_cast<zip_uint64_t>(i), 0);
    if (name.size() > 4 && name.compare(name.size() - 4, 4, ".npy") == 0)
      out.push_back(name.substr(0, name.size() - 4));
  }
  return out;
}

bool NpzReader::has(const std::string& name) const
{
  return zip_name_locate(static_cast<zip_t*>(zip_), (name + ".npy").c_str(), 0) >= 0;
}

NpyArray NpzReader::read(const std::string& name) const
{
  zip_t* z = static_cast<zip_t*>(zip_);
  const std::string member = name + ".npy";
  const std::string what = fmt::format("{}: array '{}'", path_, name);
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat(z, member.c_str(), 0, &st) != 0)
    throw DataError(fmt::format("{}: missing required array '{}' (has: {})", path_, name, fmt::join(names(), ", ")));
  zip_file_t* f = zip_fopen(z, member.c_str(), 0);
  if (!f)
    throw DataError(fmt::format("{}: cannot open member: {}", what, zip_strerror(z)));
  std::vector<uint8_t> buf(static_cast<size_t>(st.size));
  zip_int64_t got = 0;
  while (got < static_cast<zip_int64_t>(buf.size()))
  {
    const zip_int64_t r = zip_fread(f, buf.data() + got, buf.size() - static_cast<size_t>(got));
    if (r < 0)
    {
      const std::string msg = zip_file_strerror(f);
      zip_fclose(f);
      throw DataError(fmt::format("{}: read failed: {} (corrupt file?)", what, msg));
    }
    if (r == 0)
      break;
    got += r;
  }
  // A final zero-length read lets libzip verify the CRC.
  uint8_t dummy;
  const zip_int64_t tail = zip_fread(f, &dummy, 1);
  const std::string tail_msg = tail < 0 ? zip_file_strerror(f) : "";
  zip_fclose(f);
  if (tail < 0)
    throw DataError(fmt::format("{}: {} (corrupt file)", what, tail_msg));
  if (got != static_cast<zip_int64_t>(buf.size()))
    throw DataError(fmt::format("{}: truncated member ({} of {} bytes)", what, got, buf.size()));
  return decodeNpy(buf.data(), buf.size(), what);
}

void verifyZipArchive(const std::string& path)
{
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &err);
  if (!z)
    throw DataError(fmt::format("{}: not a readable zip archive (error {}; truncated or corrupt?)", path, err));
  std::vector<uint8_t> buf(1 << 16);
  const zip_int64_t n = zip_get_num_entries(z, 0);
  for (zip_int64_t i = 0; i < n; ++i)
  {
    zip_file_t* f = zip_fopen_index(z, static_cast<zip_uint64_t>(i), 0);
    const std::string name = zip_get_name(z, static_cast<zip_uint64_t>(i), 0);
    if (!f)
    {
      zip_discard(z);
      throw DataError(fmt::format("{}: member {} cannot be opened (corrupt file)", path, name));
    }
    zip_int64_t r;
    while ((r = zip_fread(f, buf.data(), buf.size())) > 0)
    {
    }
    const std::string msg = r < 0 ? zip_file_strerror(f) : "";
    zip_fclose(f);
    if (r < 0)
    {
      zip_discard(z);
      throw DataError(fmt::format("{}: member {}: {} (corrupt file)", path, name, msg));
    }
  }
  zip_discard(z);
}

void writeNpz(const std::string& path, const std::vector<std::pair<std::string, NpyArray>>& arrays)
{
  namespace fs = std::filesystem;
  const fs::path final_path(path);
  if (final_path.has_parent_path())
    fs::create_directories(final_path.parent_path());
  std::random_device rd;
  const std::string tmp = fmt::format("{}.tmp-{}-{:x}", path, ::getpid(), rd());
  std::vector<std::vector<uint8_t>> blobs;
  blobs.reserve(arrays.size());
  for (const auto& kv : arrays)
    blobs.push_back(encodeNpy(kv.second));

  int err = 0;
  zip_t* z = zip_open(tmp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  if (!z)
    throw DataError(fmt::format("{}: cannot create file (error {})", tmp, err));
  auto fail = [&](const std::string& what) {
    const std::string msg = fmt::format("{}: {}: {}", path, what, zip_strerror(z));
    zip_discard(z);
    std::remove(tmp.c_str());
    throw DataError(msg);
  };
  for (size_t i = 0; i < arrays.size(); ++i)
  {
    zip_source_t* src = zip_source_buffer(z, blobs[i].data(), blobs[i].size(), 0);
    if (!src)
      fail("cannot create zip source");
    const zip_int64_t idx = zip_file_add(z, (arrays[i].first + ".npy").c_str(), src, ZIP_FL_OVERWRITE);
    if (idx < 0)
    {
      zip_source_free(src);
      fail("cannot add member " + arrays[i].first);
    }
    zip_set_file_compression(z, static_cast<zip_uint64_t>(idx), ZIP_CM_STORE, 0);
  }
  if (zip_close(z) != 0)
  {
    const std::string msg = fmt::format("{}: writing failed: {}", path, zip_strerror(z));
    zip_discard(z);
    std::remove(tmp.c_str());
    throw DataError(msg);
  }
  fsyncPath(tmp);
  std::error_code ec;
  fs::rename(tmp, final_path, ec);
  if (ec)
  {
    std::remove(tmp.c_str());
    throw DataError(fmt::format("{}: cannot move the finished file into place: {}", path, ec.message()));
  }
}

}  // namespace data
}  // namespace pldm
