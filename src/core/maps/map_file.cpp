// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/maps/map_file.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

namespace alandr
{
namespace maps
{
namespace
{
std::string trim(const std::string& s)
{
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b])))
  {
    ++b;
  }
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1])))
  {
    --e;
  }
  return s.substr(b, e - b);
}

/// Drops a trailing "# comment" that is not inside quotes (YAML needs whitespace before '#').
std::string stripComment(const std::string& line)
{
  char quote = 0;
  for (size_t i = 0; i < line.size(); ++i)
  {
    const char c = line[i];
    if (quote)
    {
      if (c == quote)
      {
        quote = 0;
      }
    }
    else if (c == '\'' || c == '"')
    {
      quote = c;
    }
    else if (c == '#' && (i == 0 || std::isspace(static_cast<unsigned char>(line[i - 1]))))
    {
      return line.substr(0, i);
    }
  }
  return line;
}

std::string unquote(const std::string& v)
{
  if (v.size() >= 2 && (v.front() == '\'' || v.front() == '"') && v.back() == v.front())
  {
    return v.substr(1, v.size() - 2);
  }
  return v;
}

std::string fieldError(const std::string& source, const std::string& key, const std::string& what)
{
  return "map file '" + source + "': field '" + key + "': " + what;
}

/// A decimal number in any YAML float spelling (1e-9, 1.0e-2, .5, +0.05, 5E-2), finite. strtod alone would also
/// take hex, "inf" and "nan", which the Python loader (and YAML) do not.
bool parseDouble(const std::string& text, double& out)
{
  static const std::regex number(R"([-+]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][-+]?[0-9]+)?)");
  const std::string t = trim(text);
  if (!std::regex_match(t, number))
  {
    return false;
  }
  out = std::strtod(t.c_str(), nullptr);
  return std::isfinite(out);
}

using KeyValues = std::map<std::string, std::string>;

/// The flat "key: value" pairs of a map_server YAML text, values trimmed but still quoted. Throws MapFileError on an
/// indented line, a line without a key and a key that appears twice.
KeyValues readKeyValues(const std::string& text, const std::string& source)
{
  KeyValues kv;
  std::istringstream in(text);
  std::string raw;
  int line_no = 0;
  while (std::getline(in, raw))
  {
    ++line_no;
    const std::string line = trim(stripComment(raw));
    if (line.empty() || line == "---" || line == "...")
    {
      continue;
    }
    if (std::isspace(static_cast<unsigned char>(raw[0])))
    {
      throw MapFileError("map file '" + source + "': line " + std::to_string(line_no) +
                         ": nested or indented entries are not part of the map_server format: '" + line + "'");
    }
    const size_t colon = line.find(':');
    if (colon == std::string::npos || colon == 0)
    {
      throw MapFileError("map file '" + source + "': line " + std::to_string(line_no) +
                         ": expected 'key: value', got '" + line + "'");
    }
    const std::string key = unquote(trim(line.substr(0, colon)));
    const std::string value = trim(line.substr(colon + 1));
    if (kv.count(key))
    {
      throw MapFileError(fieldError(source, key, "appears twice (line " + std::to_string(line_no) + ")"));
    }
    kv[key] = value;
  }
  return kv;
}

const std::string& requiredField(const KeyValues& kv, const std::string& key, const std::string& source)
{
  auto it = kv.find(key);
  if (it == kv.end())
  {
    throw MapFileError("map file '" + source + "': missing field '" + key + "'");
  }
  return it->second;
}

double numberField(const KeyValues& kv, const std::string& key, const std::string& source)
{
  const std::string& text = requiredField(kv, key, source);
  double v;
  if (!parseDouble(unquote(text), v))
  {
    throw MapFileError(fieldError(source, key, "expected a number, got '" + text + "'"));
  }
  return v;
}

std::string imageField(const KeyValues& kv, const std::string& source)
{
  const std::string image = unquote(requiredField(kv, "image", source));
  if (image.empty())
  {
    throw MapFileError(fieldError(source, "image", "is empty"));
  }
  return image;
}

double resolutionField(const KeyValues& kv, const std::string& source)
{
  const double resolution = numberField(kv, "resolution", source);
  if (!(resolution >= MIN_RESOLUTION && resolution <= MAX_RESOLUTION))
  {
    throw MapFileError(fieldError(
        source, "resolution", "expected a number in [0.0001, 100] (m per cell), got '" + kv.at("resolution") + "'"));
  }
  return resolution;
}

/// "[x, y, yaw]": exactly three numbers.
Pose2D originField(const KeyValues& kv, const std::string& source)
{
  const std::string& v = requiredField(kv, "origin", source);
  if (v.size() < 2 || v.front() != '[' || v.back() != ']')
  {
    throw MapFileError(fieldError(source, "origin", "expected [x, y, yaw], got '" + v + "'"));
  }
  std::vector<double> numbers;
  std::istringstream items(v.substr(1, v.size() - 2));
  std::string item;
  while (std::getline(items, item, ','))
  {
    double d;
    if (!parseDouble(item, d))
    {
      throw MapFileError(fieldError(source, "origin", "expected [x, y, yaw] numbers, got '" + v + "'"));
    }
    numbers.push_back(d);
  }
  if (numbers.size() != 3)
  {
    throw MapFileError(fieldError(
        source, "origin", "expected 3 numbers [x, y, yaw], got " + std::to_string(numbers.size()) + " in '" + v + "'"));
  }
  return Pose2D(numbers[0], numbers[1], numbers[2]);
}

bool negateField(const KeyValues& kv, const std::string& source)
{
  const std::string& text = requiredField(kv, "negate", source);
  const std::string v = unquote(text);
  if (v == "0" || v == "false" || v == "False")
  {
    return false;
  }
  if (v == "1" || v == "true" || v == "True")
  {
    return true;
  }
  throw MapFileError(fieldError(source, "negate", "expected 0 or 1, got '" + text + "'"));
}

/// 0 <= free_thresh < occupied_thresh <= 1; the messages quote the values as written in kv.
void checkThresholds(const MapMetadata& meta, const KeyValues& kv, const std::string& source)
{
  if (meta.occupied_thresh < 0.0 || meta.occupied_thresh > 1.0)
  {
    throw MapFileError(
        fieldError(source, "occupied_thresh", "expected a value in [0, 1], got '" + kv.at("occupied_thresh") + "'"));
  }
  if (meta.free_thresh < 0.0 || meta.free_thresh > 1.0)
  {
    throw MapFileError(
        fieldError(source, "free_thresh", "expected a value in [0, 1], got '" + kv.at("free_thresh") + "'"));
  }
  if (meta.free_thresh >= meta.occupied_thresh)
  {
    throw MapFileError(
        fieldError(source, "free_thresh",
                   "must be below occupied_thresh (" + kv.at("free_thresh") + " >= " + kv.at("occupied_thresh") + ")"));
  }
}

/// The optional mode field; `fallback` when it is absent.
MapMode modeField(const KeyValues& kv, const std::string& source, MapMode fallback)
{
  auto mode = kv.find("mode");
  if (mode == kv.end())
  {
    return fallback;
  }
  const std::string v = unquote(mode->second);
  if (v == "trinary")
  {
    return MapMode::TRINARY;
  }
  if (v == "scale")
  {
    return MapMode::SCALE;
  }
  if (v == "raw")
  {
    return MapMode::RAW;
  }
  throw MapFileError(fieldError(source, "mode", "expected trinary, scale or raw, got '" + mode->second + "'"));
}

std::string dirName(const std::string& path)
{
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

std::string baseName(const std::string& path)
{
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

/// Reads the next header token of a PGM, skipping whitespace and '#' comments. Returns false at end of data.
bool pgmToken(const std::string& data, size_t& pos, std::string& token)
{
  while (pos < data.size())
  {
    const char c = data[pos];
    if (c == '#')
    {
      while (pos < data.size() && data[pos] != '\n' && data[pos] != '\r')
      {
        ++pos;
      }
    }
    else if (std::isspace(static_cast<unsigned char>(c)))
    {
      ++pos;
    }
    else
    {
      break;
    }
  }
  const size_t start = pos;
  while (pos < data.size() && !std::isspace(static_cast<unsigned char>(data[pos])) && data[pos] != '#')
  {
    ++pos;
  }
  token = data.substr(start, pos - start);
  return !token.empty();
}

int pgmInt(const std::string& data, size_t& pos, const std::string& path, const char* what)
{
  std::string token;
  if (!pgmToken(data, pos, token))
  {
    throw MapFileError("image file '" + path + "': truncated header, missing " + what);
  }
  for (char c : token)
  {
    if (!std::isdigit(static_cast<unsigned char>(c)))
    {
      throw MapFileError("image file '" + path + "': " + what + " is not a number: '" + token + "'");
    }
  }
  if (token.size() > 9)
  {
    throw MapFileError("image file '" + path + "': " + what + " too large: '" + token + "'");
  }
  return std::stoi(token);
}

/// What a PGM header says, and where its pixels start.
struct PgmHeader
{
  bool binary = true;  ///< P5 (false: P2, ASCII)
  int width = 0;
  int height = 0;
  int maxval = 0;
  size_t count = 0;      ///< width * height
  size_t pixels_at = 0;  ///< offset just past the maxval token
};

/// The whole file as bytes; MapFileError "<what> '<path>': cannot open: <reason>" when it cannot be read.
std::string readWholeFile(const std::string& path, const char* what)
{
  std::ifstream f(path, std::ios::binary);
  if (!f)
  {
    throw MapFileError(std::string(what) + " '" + path + "': cannot open: " + std::strerror(errno));
  }
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// Reads and checks the magic number, width, height and maxval; refuses an image of more than MAX_MAP_CELLS cells.
PgmHeader readPgmHeader(const std::string& data, const std::string& path)
{
  if (data.size() < 2 || data[0] != 'P' || (data[1] != '5' && data[1] != '2'))
  {
    throw MapFileError("image file '" + path + "': not a PGM (expected magic P5 or P2, got '" + data.substr(0, 2) +
                       "')");
  }
  PgmHeader h;
  h.binary = data[1] == '5';
  size_t pos = 2;
  h.width = pgmInt(data, pos, path, "width");
  h.height = pgmInt(data, pos, path, "height");
  h.maxval = pgmInt(data, pos, path, "maxval");
  if (h.width <= 0 || h.height <= 0)
  {
    throw MapFileError("image file '" + path + "': empty image (" + std::to_string(h.width) + " x " +
                       std::to_string(h.height) + ")");
  }
  if (h.maxval <= 0 || h.maxval > 65535)
  {
    throw MapFileError("image file '" + path + "': maxval " + std::to_string(h.maxval) + " outside 1..65535");
  }
  h.count = static_cast<size_t>(h.width) * static_cast<size_t>(h.height);
  if (h.count > MAX_MAP_CELLS)
  {
    throw MapFileError("image file '" + path + "': " + std::to_string(h.width) + " x " + std::to_string(h.height) +
                       " = " + std::to_string(h.count) + " cells, more than the limit of " +
                       std::to_string(MAX_MAP_CELLS) + " (2^28)");
  }
  h.pixels_at = pos;
  return h;
}

/// A pixel value 0..maxval as 0..255 (rounded).
uint8_t scalePixel(int v, int maxval)
{
  return maxval == 255 ? static_cast<uint8_t>(v) : static_cast<uint8_t>((v * 255 + maxval / 2) / maxval);
}

/// The P5 raster: one byte per pixel, two (big-endian) when maxval > 255.
std::vector<uint8_t> binaryPixels(const std::string& data, const PgmHeader& h, const std::string& path)
{
  size_t pos = h.pixels_at;
  // Exactly one whitespace byte separates maxval from the raster.
  if (pos >= data.size() || !std::isspace(static_cast<unsigned char>(data[pos])))
  {
    throw MapFileError("image file '" + path + "': truncated: no pixel data after the header");
  }
  ++pos;
  const size_t bytes_per_pixel = h.maxval > 255 ? 2 : 1;
  const size_t need = h.count * bytes_per_pixel;
  if (data.size() - pos < need)
  {
    throw MapFileError("image file '" + path + "': truncated pixel data: expected " + std::to_string(need) +
                       " bytes, got " + std::to_string(data.size() - pos));
  }
  std::vector<uint8_t> pixels(h.count);  // only now: the file holds them
  for (size_t i = 0; i < h.count; ++i)
  {
    int v;
    if (bytes_per_pixel == 1)
    {
      v = static_cast<unsigned char>(data[pos + i]);
    }
    else
    {
      v = (static_cast<unsigned char>(data[pos + 2 * i]) << 8) | static_cast<unsigned char>(data[pos + 2 * i + 1]);
    }
    if (v > h.maxval)
    {
      throw MapFileError("image file '" + path + "': pixel " + std::to_string(i) + " value " + std::to_string(v) +
                         " exceeds maxval " + std::to_string(h.maxval));
    }
    pixels[i] = scalePixel(v, h.maxval);
  }
  return pixels;
}

/// The P2 raster: whitespace-separated decimal values.
std::vector<uint8_t> asciiPixels(const std::string& data, const PgmHeader& h, const std::string& path)
{
  size_t pos = h.pixels_at;
  std::vector<uint8_t> pixels;
  // Grows with the values the file holds (each takes 2 bytes but the last), never to what the header claims.
  pixels.reserve(std::min(h.count, (data.size() - pos) / 2 + 1));
  for (size_t i = 0; i < h.count; ++i)
  {
    std::string token;
    if (!pgmToken(data, pos, token))
    {
      throw MapFileError("image file '" + path + "': truncated pixel data: expected " + std::to_string(h.count) +
                         " values, got " + std::to_string(i));
    }
    int v = -1;
    if (token.size() <= 6 && token.find_first_not_of("0123456789") == std::string::npos)
    {
      v = std::stoi(token);
    }
    if (v < 0)
    {
      throw MapFileError("image file '" + path + "': pixel " + std::to_string(i) + " value '" + token +
                         "' is not a number in 0.." + std::to_string(h.maxval));
    }
    if (v > h.maxval)
    {
      throw MapFileError("image file '" + path + "': pixel " + std::to_string(i) + " value " + token +
                         " exceeds maxval " + std::to_string(h.maxval));
    }
    pixels.push_back(scalePixel(v, h.maxval));
  }
  return pixels;
}
}  // namespace

MapMetadata parseMapYaml(const std::string& text, const std::string& source)
{
  const KeyValues kv = readKeyValues(text, source);
  MapMetadata meta;
  meta.image = imageField(kv, source);
  meta.image_path = meta.image.front() == '/' ? meta.image : dirName(source) + meta.image;
  meta.resolution = resolutionField(kv, source);
  meta.origin = originField(kv, source);
  meta.negate = negateField(kv, source);
  meta.occupied_thresh = numberField(kv, "occupied_thresh", source);
  meta.free_thresh = numberField(kv, "free_thresh", source);
  checkThresholds(meta, kv, source);
  meta.mode = modeField(kv, source, meta.mode);
  return meta;
}

MapMetadata readMapYaml(const std::string& yaml_path)
{
  return parseMapYaml(readWholeFile(yaml_path, "map file"), yaml_path);
}

GrayImage readPgm(const std::string& path)
{
  const std::string data = readWholeFile(path, "image file");
  const PgmHeader header = readPgmHeader(data, path);
  GrayImage img;
  img.width = header.width;
  img.height = header.height;
  img.pixels = header.binary ? binaryPixels(data, header, path) : asciiPixels(data, header, path);
  return img;
}

void writePgm(const std::string& path, const GrayImage& image, const std::string& comment)
{
  std::ofstream f(path, std::ios::binary);
  if (!f)
  {
    throw MapFileError("image file '" + path + "': cannot write");
  }
  f << "P5\n";
  if (!comment.empty())
  {
    f << "# " << comment << "\n";
  }
  f << image.width << " " << image.height << "\n255\n";
  f.write(reinterpret_cast<const char*>(image.pixels.data()), static_cast<std::streamsize>(image.pixels.size()));
  if (!f)
  {
    throw MapFileError("image file '" + path + "': write failed");
  }
}

OccupancyMap imageToMap(const GrayImage& image, const MapMetadata& meta)
{
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<size_t>(image.width) * static_cast<size_t>(image.height))
  {
    throw MapFileError("image file '" + meta.image_path + "': empty or inconsistent image");
  }
  OccupancyMap map;
  map.width = image.width;
  map.height = image.height;
  map.resolution = meta.resolution;
  map.origin = meta.origin;
  map.data.assign(image.pixels.size(), CELL_UNKNOWN);
  for (int row = 0; row < image.height; ++row)
  {
    const int cy = image.height - 1 - row;
    for (int cx = 0; cx < image.width; ++cx)
    {
      int v = image.pixels[static_cast<size_t>(row) * image.width + cx];
      if (meta.negate)
      {
        v = 255 - v;
      }
      int8_t value;
      if (meta.mode == MapMode::RAW)
      {
        value = static_cast<int8_t>(v);
      }
      else
      {
        const double occ = (255.0 - v) / 255.0;
        if (occ > meta.occupied_thresh)
        {
          value = CELL_OCCUPIED;
        }
        else if (occ < meta.free_thresh)
        {
          value = CELL_FREE;
        }
        else if (meta.mode == MapMode::TRINARY)
        {
          value = CELL_UNKNOWN;
        }
        else
        {
          const double ratio = (occ - meta.free_thresh) / (meta.occupied_thresh - meta.free_thresh);
          value = static_cast<int8_t>(1 + 98 * ratio);
        }
      }
      map.data[static_cast<size_t>(cy) * map.width + cx] = value;
    }
  }
  return map;
}

OccupancyMap loadMap(const std::string& yaml_path)
{
  const MapMetadata meta = readMapYaml(yaml_path);
  GrayImage image;
  try
  {
    image = readPgm(meta.image_path);
  }
  catch (const MapFileError& e)
  {
    throw MapFileError(fieldError(yaml_path, "image", e.what()));
  }
  return imageToMap(image, meta);
}

GrayImage mapToImage(const OccupancyMap& map, const SaveThresholds& thresholds)
{
  GrayImage img;
  img.width = map.width;
  img.height = map.height;
  img.pixels.resize(map.data.size());
  for (int cy = 0; cy < map.height; ++cy)
  {
    const int row = map.height - 1 - cy;
    for (int cx = 0; cx < map.width; ++cx)
    {
      const int v = map.at(cx, cy);
      uint8_t pixel = 205;
      if (v >= 0 && v <= thresholds.free)
      {
        pixel = 254;
      }
      else if (v >= thresholds.occupied)
      {
        pixel = 0;
      }
      img.pixels[static_cast<size_t>(row) * map.width + cx] = pixel;
    }
  }
  return img;
}

std::string saveMap(const OccupancyMap& map, const std::string& base_path, const SaveThresholds& thresholds)
{
  if (map.width <= 0 || map.height <= 0 || map.data.size() != static_cast<size_t>(map.width) * map.height ||
      !(map.resolution > 0.0))
  {
    throw MapFileError("map file '" + base_path + ".yaml': refusing to save an empty or inconsistent map (" +
                       std::to_string(map.width) + " x " + std::to_string(map.height) + ", " +
                       std::to_string(map.data.size()) + " cells, resolution " + std::to_string(map.resolution) + ")");
  }
  const std::string pgm_path = base_path + ".pgm";
  const std::string yaml_path = base_path + ".yaml";
  char comment[64];
  std::snprintf(comment, sizeof(comment), "CREATOR: alandr map_saver %.3f m/pix", map.resolution);
  writePgm(pgm_path, mapToImage(map, thresholds), comment);

  std::ofstream f(yaml_path);
  if (!f)
  {
    throw MapFileError("map file '" + yaml_path + "': cannot write");
  }
  auto number = [](double v)
  {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%f", v);
    return std::string(buf);
  };
  f << "image: " << baseName(pgm_path) << "\nresolution: " << number(map.resolution) << "\norigin: ["
    << number(map.origin.x) << ", " << number(map.origin.y) << ", " << number(map.origin.theta)
    << "]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n\n";
  if (!f)
  {
    throw MapFileError("map file '" + yaml_path + "': write failed");
  }
  return yaml_path;
}
}  // namespace maps
}  // namespace alandr
