// SPDX-License-Identifier: BSD-3-Clause
// map_server YAML + PGM files: the committed 10 x 10 fixtures, round trips, map_server/map_saver conventions, and
// every error case naming the file and the field.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <sys/resource.h>
#include <unistd.h>

#include "alandr/maps/map_file.h"

namespace
{
using alandr::maps::GrayImage;
using alandr::maps::MapFileError;
using alandr::maps::MapMetadata;
using alandr::maps::OccupancyMap;

const std::string DATA = ALANDR_TEST_DATA_DIR;

std::string tempDir()
{
  static std::string dir;
  if (dir.empty())
  {
    char pattern[] = "/tmp/alandr_map_file_test_XXXXXX";
    dir = mkdtemp(pattern);
  }
  return dir;
}

void writeFile(const std::string& path, const std::string& text)
{
  std::ofstream f(path, std::ios::binary);
  f << text;
}

std::string readFile(const std::string& path)
{
  std::ifstream f(path, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// The YAML text ROS 1 map_saver writes (map_saver.cpp's fprintf), for an image called NAME.
std::string mapSaverYaml(const std::string& image)
{
  return "image: " + image +
         "\nresolution: 0.100000\norigin: [-0.500000, -0.500000, 0.000000]\nnegate: 0\noccupied_thresh: 0.65\n"
         "free_thresh: 0.196\n\n";
}

/// Expects loadMap/readMapYaml on `yaml_text` (written next to the 10 x 10 PGM) to fail naming the file and `field`.
void expectYamlError(const std::string& yaml_text, const std::string& field, const std::string& name)
{
  const std::string pgm = tempDir() + "/ten.pgm";
  writeFile(pgm, readFile(DATA + "/ten_by_ten.pgm"));
  const std::string yaml = tempDir() + "/" + name + ".yaml";
  writeFile(yaml, yaml_text);
  try
  {
    alandr::maps::loadMap(yaml);
    ADD_FAILURE() << "no error for " << name << ":\n" << yaml_text;
  }
  catch (const MapFileError& e)
  {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(yaml), std::string::npos) << "message does not name the file: " << msg;
    EXPECT_NE(msg.find("'" + field + "'"), std::string::npos) << "message does not name '" << field << "': " << msg;
  }
}

std::string withoutLine(const std::string& text, const std::string& key)
{
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line))
  {
    if (line.rfind(key + ":", 0) != 0)
    {
      out += line + "\n";
    }
  }
  return out;
}

std::string replaced(const std::string& text, const std::string& key, const std::string& value)
{
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line))
  {
    out += (line.rfind(key + ":", 0) == 0 ? key + ": " + value : line) + "\n";
  }
  return out;
}

void expectTenByTen(const OccupancyMap& map)
{
  ASSERT_EQ(map.width, 10);
  ASSERT_EQ(map.height, 10);
  EXPECT_DOUBLE_EQ(map.resolution, 0.1);
  EXPECT_DOUBLE_EQ(map.origin.x, -0.5);
  EXPECT_DOUBLE_EQ(map.origin.y, -0.5);
  EXPECT_DOUBLE_EQ(map.origin.theta, 0.0);
  // Border occupied, inside free; image row r is map row 9 - r.
  for (int i = 0; i < 10; ++i)
  {
    EXPECT_EQ(map.at(i, 0), 100);
    EXPECT_EQ(map.at(i, 9), 100);
    EXPECT_EQ(map.at(0, i), 100);
    EXPECT_EQ(map.at(9, i), 100);
  }
  EXPECT_EQ(map.at(5, 5), 0);
  // The grey patch at image rows 2-3, columns 6-7 -> map rows 6-7.
  EXPECT_EQ(map.at(6, 7), -1);
  EXPECT_EQ(map.at(7, 6), -1);
  EXPECT_EQ(map.at(6, 5), 0);
  // The black pixel at image row 6, column 3 -> map row 3.
  EXPECT_EQ(map.at(3, 3), 100);
  EXPECT_EQ(map.at(3, 6), 0);
}
}  // namespace

TEST(MapFile, LoadsTenByTenAsMapServerDoes)
{
  expectTenByTen(alandr::maps::loadMap(DATA + "/ten_by_ten.yaml"));
}

TEST(MapFile, LoadsAsciiPgmWithCommentsQuotesAndMode)
{
  const MapMetadata meta = alandr::maps::readMapYaml(DATA + "/ten_by_ten_ascii.yaml");
  EXPECT_EQ(meta.image, "ten_by_ten_ascii.pgm");
  EXPECT_EQ(meta.image_path, DATA + "/ten_by_ten_ascii.pgm");
  EXPECT_EQ(meta.mode, alandr::maps::MapMode::TRINARY);
  const OccupancyMap ascii = alandr::maps::loadMap(DATA + "/ten_by_ten_ascii.yaml");
  expectTenByTen(ascii);
  EXPECT_EQ(ascii.data, alandr::maps::loadMap(DATA + "/ten_by_ten.yaml").data);
}

TEST(MapFile, LoadsTheYamlRosMapSaverWrites)
{
  const std::string pgm = tempDir() + "/saver.pgm";
  writeFile(pgm, readFile(DATA + "/ten_by_ten.pgm"));
  writeFile(tempDir() + "/saver.yaml", mapSaverYaml("saver.pgm"));
  expectTenByTen(alandr::maps::loadMap(tempDir() + "/saver.yaml"));
  // An absolute image path works as well.
  writeFile(tempDir() + "/saver_abs.yaml", mapSaverYaml(pgm));
  expectTenByTen(alandr::maps::loadMap(tempDir() + "/saver_abs.yaml"));
}

TEST(MapFile, RoundTripKeepsEveryCellAndTheGeometry)
{
  std::mt19937 rng(42);
  for (int trial = 0; trial < 20; ++trial)
  {
    OccupancyMap map;
    map.width = 1 + static_cast<int>(rng() % 60);
    map.height = 1 + static_cast<int>(rng() % 40);
    map.resolution = 0.01 * (1 + rng() % 20);
    map.origin = alandr::Pose2D(-5.0 + 0.25 * (rng() % 40), -3.0 + 0.125 * (rng() % 40), 0.0);
    const int8_t values[3] = {-1, 0, 100};
    for (int i = 0; i < map.width * map.height; ++i)
    {
      map.data.push_back(values[rng() % 3]);
    }
    const std::string base = tempDir() + "/round_" + std::to_string(trial);
    const std::string yaml = alandr::maps::saveMap(map, base);
    EXPECT_EQ(yaml, base + ".yaml");
    const OccupancyMap back = alandr::maps::loadMap(yaml);
    ASSERT_EQ(back.width, map.width);
    ASSERT_EQ(back.height, map.height);
    EXPECT_NEAR(back.resolution, map.resolution, 1e-6);
    EXPECT_NEAR(back.origin.x, map.origin.x, 1e-6);
    EXPECT_NEAR(back.origin.y, map.origin.y, 1e-6);
    EXPECT_EQ(back.data, map.data) << "trial " << trial;
  }
}

TEST(MapFile, SavedFilesFollowMapSaverFormat)
{
  OccupancyMap map;
  map.width = 4;
  map.height = 2;
  map.resolution = 0.05;
  map.origin = alandr::Pose2D(1.5, -2.0, 0.0);
  // Bottom row: 0, 25, 26, 64; top row: 65, 100, -1, 50.
  map.data = {0, 25, 26, 64, 65, 100, -1, 50};
  alandr::maps::saveMap(map, tempDir() + "/fmt");
  const std::string yaml = readFile(tempDir() + "/fmt.yaml");
  EXPECT_NE(yaml.find("image: fmt.pgm\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("resolution: 0.050000\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("origin: [1.500000, -2.000000, 0.000000]\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("mode: trinary\n"), std::string::npos) << yaml;
  const GrayImage img = alandr::maps::readPgm(tempDir() + "/fmt.pgm");
  ASSERT_EQ(img.width, 4);
  ASSERT_EQ(img.height, 2);
  // Top image row is the map's top row: 65 -> 0, 100 -> 0, -1 -> 205, 50 -> 205; bottom: 0, 25 -> 254, 26, 64 -> 205.
  const std::vector<uint8_t> expected = {0, 0, 205, 205, 254, 254, 205, 205};
  EXPECT_EQ(img.pixels, expected);
  const std::string pgm = readFile(tempDir() + "/fmt.pgm");
  EXPECT_EQ(pgm.rfind("P5\n", 0), 0u);
  EXPECT_EQ(pgm.size(), pgm.find("255\n") + 4 + 8) << "header then exactly width * height bytes";
}

TEST(MapFile, NegateScaleAndRawModes)
{
  GrayImage img;
  img.width = 4;
  img.height = 1;
  img.pixels = {0, 100, 205, 255};
  MapMetadata meta;
  meta.occupied_thresh = 0.65;
  meta.free_thresh = 0.196;
  // p = (255 - v) / 255 = 1, 0.61, 0.196, 0.
  OccupancyMap m = alandr::maps::imageToMap(img, meta);
  EXPECT_EQ(m.data, (std::vector<int8_t>{100, -1, -1, 0}));
  meta.negate = true;  // p = v / 255 = 0, 0.39, 0.80, 1
  m = alandr::maps::imageToMap(img, meta);
  EXPECT_EQ(m.data, (std::vector<int8_t>{0, -1, 100, 100}));
  meta.negate = false;
  meta.mode = alandr::maps::MapMode::SCALE;
  m = alandr::maps::imageToMap(img, meta);
  EXPECT_EQ(m.data[0], 100);
  EXPECT_EQ(m.data[3], 0);
  const double ratio = ((255.0 - 100) / 255.0 - 0.196) / (0.65 - 0.196);
  EXPECT_EQ(m.data[1], static_cast<int8_t>(1 + 98 * ratio));
  meta.mode = alandr::maps::MapMode::RAW;
  img.pixels = {0, 50, 100, 7};
  m = alandr::maps::imageToMap(img, meta);
  EXPECT_EQ(m.data, (std::vector<int8_t>{0, 50, 100, 7}));
}

TEST(MapFile, SixteenBitPgmIsRescaled)
{
  std::string pgm = "P5\n2 1\n65535\n";
  pgm += std::string("\xff\xff\x00\x00", 4);
  writeFile(tempDir() + "/sixteen.pgm", pgm);
  const GrayImage img = alandr::maps::readPgm(tempDir() + "/sixteen.pgm");
  EXPECT_EQ(img.pixels, (std::vector<uint8_t>{255, 0}));
}

TEST(MapFileErrors, MissingYamlFileNamesTheFile)
{
  try
  {
    alandr::maps::loadMap(tempDir() + "/does_not_exist.yaml");
    FAIL() << "no error";
  }
  catch (const MapFileError& e)
  {
    EXPECT_NE(std::string(e.what()).find("does_not_exist.yaml"), std::string::npos) << e.what();
  }
}

TEST(MapFileErrors, EveryRequiredFieldMissing)
{
  const std::string good = mapSaverYaml("ten.pgm");
  for (const char* key : {"image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"})
  {
    expectYamlError(withoutLine(good, key), key, std::string("missing_") + key);
  }
}

TEST(MapFileErrors, MalformedOrInconsistentValues)
{
  const std::string good = mapSaverYaml("ten.pgm");
  expectYamlError(replaced(good, "resolution", "abc"), "resolution", "res_text");
  expectYamlError(replaced(good, "resolution", "-0.05"), "resolution", "res_negative");
  expectYamlError(replaced(good, "resolution", "0"), "resolution", "res_zero");
  expectYamlError(replaced(good, "origin", "[1.0, 2.0]"), "origin", "origin_two");
  expectYamlError(replaced(good, "origin", "1.0, 2.0, 0.0"), "origin", "origin_not_list");
  expectYamlError(replaced(good, "origin", "[1.0, x, 0.0]"), "origin", "origin_text");
  expectYamlError(replaced(good, "negate", "2"), "negate", "negate_two");
  expectYamlError(replaced(good, "occupied_thresh", "1.5"), "occupied_thresh", "occ_high");
  expectYamlError(replaced(good, "free_thresh", "-0.1"), "free_thresh", "free_negative");
  expectYamlError(replaced(good, "free_thresh", "0.7"), "free_thresh", "free_above_occ");
  expectYamlError(good + "mode: fancy\n", "mode", "mode_bad");
  expectYamlError(good + "resolution: 0.1\n", "resolution", "duplicate");
  expectYamlError(replaced(good, "image", "''"), "image", "image_empty");
}

TEST(MapFileErrors, NestedYamlIsRefusedWithTheLine)
{
  const std::string yaml = tempDir() + "/nested.yaml";
  writeFile(yaml, mapSaverYaml("ten.pgm") + "extra:\n  nested: 1\n");
  try
  {
    alandr::maps::readMapYaml(yaml);
    FAIL() << "no error";
  }
  catch (const MapFileError& e)
  {
    EXPECT_NE(std::string(e.what()).find("line 9"), std::string::npos) << e.what();
  }
}

TEST(MapFileErrors, MissingTruncatedOrBadImage)
{
  struct Case
  {
    std::string name, pgm, expect;
  };
  std::string truncated_p5 = readFile(DATA + "/ten_by_ten.pgm");
  truncated_p5.resize(truncated_p5.size() - 7);
  std::string truncated_p2 = readFile(DATA + "/ten_by_ten_ascii.pgm");
  truncated_p2.resize(truncated_p2.size() / 2);
  const std::vector<Case> cases = {
      {"no_image", "", "cannot open"},
      {"truncated_p5", truncated_p5, "truncated"},
      {"truncated_p2", truncated_p2, "truncated"},
      {"header_only", "P5\n10 10\n", "missing maxval"},
      {"no_pixels", "P5\n10 10\n255", "truncated"},
      {"bad_magic", "P6\n10 10\n255\n", "not a PGM"},
      {"bad_width", "P2\nten 10\n255\n", "width"},
      {"zero_size", "P5\n0 10\n255\n", "empty image"},
      {"over_maxval", "P2\n2 1\n100\n50 200\n", "exceeds maxval"},
      {"bad_maxval", "P5\n2 1\n0\n\x01\x02", "maxval"},
  };
  for (const Case& c : cases)
  {
    const std::string pgm = tempDir() + "/" + c.name + ".pgm";
    std::remove(pgm.c_str());
    if (c.name != "no_image")
    {
      writeFile(pgm, c.pgm);
    }
    const std::string yaml = tempDir() + "/" + c.name + ".yaml";
    writeFile(yaml, mapSaverYaml(c.name + ".pgm"));
    try
    {
      alandr::maps::loadMap(yaml);
      ADD_FAILURE() << "no error for " << c.name;
    }
    catch (const MapFileError& e)
    {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(pgm), std::string::npos) << c.name << ": message does not name the image: " << msg;
      EXPECT_NE(msg.find(yaml), std::string::npos) << c.name << ": message does not name the yaml: " << msg;
      EXPECT_NE(msg.find("'image'"), std::string::npos) << c.name << ": " << msg;
      EXPECT_NE(msg.find(c.expect), std::string::npos) << c.name << ": expected '" << c.expect << "' in " << msg;
    }
  }
}

TEST(MapFileErrors, SavingAnEmptyMapOrIntoAMissingFolderFails)
{
  OccupancyMap empty;
  EXPECT_THROW(alandr::maps::saveMap(empty, tempDir() + "/empty"), MapFileError);
  OccupancyMap map;
  map.width = map.height = 1;
  map.resolution = 0.05;
  map.data = {0};
  try
  {
    alandr::maps::saveMap(map, tempDir() + "/no/such/folder/map");
    FAIL() << "no error";
  }
  catch (const MapFileError& e)
  {
    EXPECT_NE(std::string(e.what()).find("/no/such/folder/map.pgm"), std::string::npos) << e.what();
  }
}

TEST(MapFile, LoadsTheCommittedScene1MapAndSavesItBackByteForByte)
{
  // maps/scene1.{yaml,pgm}: written by mapping.launch (slam_recorder, alandr.mapping.map_files, map_saver's rules).
  const std::string yaml = std::string(ALANDR_MAPS_DIR) + "/scene1.yaml";
  const OccupancyMap map = alandr::maps::loadMap(yaml);
  EXPECT_DOUBLE_EQ(map.resolution, 0.05);
  EXPECT_DOUBLE_EQ(map.origin.theta, 0.0);
  ASSERT_GT(map.width, 160);  // scene1 is 8 m x 6 m inside its walls
  ASSERT_GT(map.height, 120);
  int cx = 0, cy = 0;
  map.worldToCell(Eigen::Vector2d(-2.7, -2.0), cx, cy);  // the start pose (map frame = world frame)
  ASSERT_TRUE(map.contains(cx, cy));
  EXPECT_EQ(map.at(cx, cy), 0);
  map.worldToCell(Eigen::Vector2d(0.0, -3.0), cx, cy);  // the south wall's inner face, below the pillar
  bool wall = false;
  for (int dy = -2; dy <= 2; ++dy)
  {
    wall = wall || (map.contains(cx, cy + dy) && map.at(cx, cy + dy) == 100);
  }
  EXPECT_TRUE(wall) << "no occupied cell within two cells of (0, -3)";
  // Our saver writes the same files again (the PGM's comment names alandr map_saver, as the Python writer's does).
  const std::string again = alandr::maps::saveMap(map, tempDir() + "/scene1_again");
  EXPECT_EQ(readFile(again).substr(readFile(again).find('\n')), readFile(yaml).substr(readFile(yaml).find('\n')));
  EXPECT_EQ(readFile(tempDir() + "/scene1_again.pgm"), readFile(std::string(ALANDR_MAPS_DIR) + "/scene1.pgm"));
}

namespace
{
/// Peak resident memory of this process so far (MB).
double maxRssMb()
{
  rusage usage;
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

/// What loadMap gives for a file: "ok W H RESOLUTION SUM" or the error message (the verdicts of cases.txt).
std::string verdict(const std::string& yaml, double& resolution)
{
  try
  {
    const OccupancyMap map = alandr::maps::loadMap(yaml);
    long sum = 0;
    for (int8_t v : map.data)
    {
      sum += v;
    }
    resolution = map.resolution;
    return "ok " + std::to_string(map.width) + " " + std::to_string(map.height) + " " + std::to_string(sum);
  }
  catch (const MapFileError& e)
  {
    return e.what();
  }
}
}  // namespace

TEST(MapFileCases, BothLoadersAcceptAndRefuseTheSharedCases)
{
  // test/data/map_cases/cases.txt: the same files and verdicts test_localization_map_files.py checks in Python.
  const std::string dir = DATA + "/map_cases";
  std::istringstream table(readFile(dir + "/cases.txt"));
  std::string line;
  int cases = 0, good = 0;
  while (std::getline(table, line))
  {
    if (line.empty() || line[0] == '#')
    {
      continue;
    }
    const size_t tab = line.find('\t');
    ASSERT_NE(tab, std::string::npos) << line;
    const std::string name = line.substr(0, tab);
    std::string expected = line.substr(tab + 1);
    for (size_t at = expected.find("{dir}"); at != std::string::npos; at = expected.find("{dir}"))
    {
      expected.replace(at, 5, dir);
    }
    double resolution = 0.0;
    const std::string got = verdict(dir + "/" + name, resolution);
    if (expected.rfind("ok ", 0) == 0)
    {
      // "ok W H RES SUM": the resolution as a number (the file may spell it 1e-2), the rest as text.
      std::istringstream fields(expected.substr(3));
      std::string w, h, sum;
      double res = 0.0;
      fields >> w >> h >> res >> sum;
      EXPECT_EQ(got, "ok " + w + " " + h + " " + sum) << name;
      EXPECT_DOUBLE_EQ(resolution, res) << name;
      ++good;
    }
    else
    {
      EXPECT_EQ(got, expected) << name;
    }
    ++cases;
  }
  EXPECT_GE(cases, 45);
  EXPECT_GE(good, 15);
}

TEST(MapFileCases, AHeaderClaimingMorePixelsThanTheFileHoldsAllocatesNothing)
{
  // A 119-byte P5 claiming 30000 x 30000 (900 MB), P2 the same, and 16384 x 16384 (the 2^28 limit, 268 MB) P5 and P2
  // with 4 to 100 pixels: the old reader sized the pixel vector first, growing the peak memory by 860 / 860 / 256 /
  // 256 MB.
  const std::string dir = DATA + "/map_cases/";
  for (const char* name : {"pgm_30000", "pgm_p2_30000", "pgm_at_limit_truncated", "pgm_p2_at_limit_truncated"})
  {
    const double before = maxRssMb();
    EXPECT_THROW(alandr::maps::readPgm(dir + name + ".pgm"), MapFileError) << name;
    EXPECT_LT(maxRssMb() - before, 16.0) << name << ": the refusal came after allocating the pixels";
  }
  // 999999999 x 999999999: was std::bad_alloc (map_server aborted, exit 134).
  try
  {
    alandr::maps::readPgm(dir + "pgm_999999999.pgm");
    FAIL() << "no error";
  }
  catch (const MapFileError& e)
  {
    EXPECT_NE(std::string(e.what()).find("more than the limit of 268435456 (2^28)"), std::string::npos) << e.what();
  }
}
