// SPDX-License-Identifier: BSD-3-Clause
// ROS map_server map files: a flat YAML file (image, resolution, origin, negate, occupied_thresh, free_thresh, mode)
// next to a grey image (PGM, P5 binary or P2 ASCII, '#' comments allowed in the header).
//
// Loading follows ROS 1 map_server's image_loader.cpp: a pixel's occupancy is p = (255 - v) / 255 (v / 255 when
// negate is set); mode trinary gives 100 when p > occupied_thresh, 0 when p < free_thresh, else -1; mode scale maps
// the band between the thresholds linearly onto 1..99; mode raw copies the pixel value. The image's top row is the
// map's last row (largest y). Saving follows map_saver.cpp: 254 for values 0..threshold_free, 0 for values
// >= threshold_occupied, 205 otherwise, and the YAML it writes (plus "mode: trinary", which map_server reads).
//
// The YAML is read line by line as flat "key: value" pairs (no nesting); a number is a decimal in any YAML float
// spelling: [+-] digits [. digits] [e|E [+-] digits], ".5" included (no hex, no '_', no .inf / .nan), quoted or not.
// resolution must lie in [MIN_RESOLUTION, MAX_RESOLUTION], an image may hold at most MAX_MAP_CELLS cells.
// alandr.mapping.map_files (Python) follows the same rules with the same messages; test/data/map_cases/cases.txt
// lists the files both must accept or refuse.
//
// A missing, truncated or inconsistent file gives a MapFileError whose message names the file, the field and the
// value, e.g. "map file 'maps/a.yaml': field 'resolution': expected a number in [0.0001, 100] (m per cell), got
// '1e-9'".
#ifndef ALANDR_MAPS_MAP_FILE_H
#define ALANDR_MAPS_MAP_FILE_H

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "alandr/maps/occupancy_map.h"

namespace alandr
{
namespace maps
{
/// Smallest and largest accepted resolution (m per cell): 0.1 mm is finer than any lidar resolves, 100 m coarser than
/// any use of a map; outside that band a value is a typo (1e-9 for 1e-2) that would give a nonsense scale.
constexpr double MIN_RESOLUTION = 1e-4;
constexpr double MAX_RESOLUTION = 100.0;

/// Most cells an image may hold: 2^28 (16384 x 16384, 819 m square at 5 cm). The map then fits one
/// nav_msgs/OccupancyGrid well below the 1 GB a roscpp subscriber accepts per message (it drops larger ones as "a
/// message of over a gigabyte"), and loading (file + pixels + cells + message copies, ~6 bytes per cell) stays
/// below 2 GB. A header claiming more is refused before anything is allocated.
constexpr size_t MAX_MAP_CELLS = size_t(1) << 28;

/// Every error of this file's functions: the message names the file and the field or the byte offset.
class MapFileError : public std::runtime_error
{
public:
  explicit MapFileError(const std::string& what) : std::runtime_error(what) {}
};

enum class MapMode
{
  TRINARY,
  SCALE,
  RAW
};

/// The contents of a map_server YAML file.
struct MapMetadata
{
  std::string image;              ///< image path as written in the file
  std::string image_path;         ///< image path resolved against the YAML file's folder (readMapYaml fills it)
  double resolution = 0.05;       ///< m per pixel
  Pose2D origin;                  ///< pose of the lower-left pixel's corner in the map frame (m, m, rad)
  bool negate = false;            ///< true: white is occupied
  double occupied_thresh = 0.65;  ///< occupancy probability above which a pixel is occupied
  double free_thresh = 0.196;     ///< occupancy probability below which a pixel is free
  MapMode mode = MapMode::TRINARY;
};

/// A grey image, row 0 at the top (as stored in the file), 8-bit values (a PGM with maxval != 255 is rescaled).
struct GrayImage
{
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  ///< width * height values, index = row * width + column
};

/// Thresholds map_saver uses to write a map (its -occ / -free options, in percent).
struct SaveThresholds
{
  int occupied = 65;  ///< values >= this are written black (0)
  int free = 25;      ///< values 0..this are written white (254); the rest grey (205)
};

/// Parses a map_server YAML file. Unknown keys are ignored (as map_server does); a missing required key (image,
/// resolution, origin, negate, occupied_thresh, free_thresh), a duplicated key, a malformed value or inconsistent
/// thresholds (need 0 <= free_thresh < occupied_thresh <= 1) or a resolution outside [MIN_RESOLUTION,
/// MAX_RESOLUTION] throw MapFileError.
MapMetadata readMapYaml(const std::string& yaml_path);

/// Parses MapMetadata from YAML text; `source` names the file in error messages and anchors relative image paths.
MapMetadata parseMapYaml(const std::string& text, const std::string& source);

/// Reads a PGM (P5 or P2, maxval 1..65535, comments in the header). Throws MapFileError naming the file on a missing
/// file, a bad header, more than MAX_MAP_CELLS pixels, or fewer pixels than the header announces (checked before the
/// pixels are allocated, so a 100-byte file claiming 30000 x 30000 pixels costs nothing).
GrayImage readPgm(const std::string& path);

/// Writes a P5 PGM with one comment line. Throws MapFileError when the file cannot be written.
void writePgm(const std::string& path, const GrayImage& image, const std::string& comment);

/// Converts an image to cells with map_server's rules (see the file comment). Throws MapFileError on an empty image.
OccupancyMap imageToMap(const GrayImage& image, const MapMetadata& meta);

/// readMapYaml + readPgm + imageToMap. Example: loadMap("test/data/ten_by_ten.yaml") gives a 10 x 10 map.
OccupancyMap loadMap(const std::string& yaml_path);

/// Converts cells to an image with map_saver's rules (see the file comment).
GrayImage mapToImage(const OccupancyMap& map, const SaveThresholds& thresholds = SaveThresholds());

/// Writes BASE.pgm and BASE.yaml as map_saver -f BASE does (the YAML names the image by its file name only).
/// Returns the YAML path. Throws MapFileError when a file cannot be written or the map is empty/inconsistent.
std::string saveMap(const OccupancyMap& map, const std::string& base_path,
                    const SaveThresholds& thresholds = SaveThresholds());
}  // namespace maps
}  // namespace alandr

#endif  // ALANDR_MAPS_MAP_FILE_H
