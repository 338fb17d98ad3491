// phyphox exports, made by the test in the app's layout (quoted headers with units, one table per
// sensor, meta/ folder, zip), read back: values, interpolation, dialects and clear errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>

#include "pdr/proto/phyphox.h"
#include "sensor_logger_files.h"
#include "temp_dir.h"

namespace {

using pdr::proto::RecordingError;
namespace phyphox = pdr::proto::phyphox;

constexpr const char* kAccelHeader =
    "\"Time (s)\",\"Acceleration x (m/s^2)\",\"Acceleration y (m/s^2)\",\"Acceleration z (m/s^2)\"\n";
constexpr const char* kGyroHeader =
    "\"Time (s)\",\"Gyroscope x (rad/s)\",\"Gyroscope y (rad/s)\",\"Gyroscope z (rad/s)\"\n";
constexpr const char* kFieldHeader =
    "\"Time (s)\",\"Magnetic field x (\xC2\xB5T)\",\"Magnetic field y (\xC2\xB5T)\",\"Magnetic "
    "field z (\xC2\xB5T)\"\n";

std::string row(double t, double x, double y, double z) {
  char line[160];
  std::snprintf(line, sizeof line, "%.6E,%.6E,%.6E,%.6E\n", t, x, y, z);
  return line;
}

// 2 s of accelerometer at 100 Hz (from t = 0.5 s of experiment time), gyroscope at 50 Hz with a
// rate ramp (interpolation is exact on a line), magnetometer at 20 Hz, two location fixes.
std::map<std::string, std::string> export_files() {
  std::string accel = kAccelHeader;
  for (int k = 0; k < 200; ++k) accel += row(0.5 + k * 0.01, 0.1 * k, -0.2, 9.81);
  std::string gyro = kGyroHeader;
  for (int k = 0; k < 110; ++k) gyro += row(0.48 + k * 0.02, 0.01 * k, 0.5, -0.25);
  std::string field = kFieldHeader;
  for (int k = 0; k < 45; ++k) field += row(0.45 + k * 0.05, 20.0, -5.0, -40.0);
  const std::string location =
      "\"Time (s)\",\"Latitude (\xC2\xB0)\",\"Longitude (\xC2\xB0)\",\"Height (m)\",\"Velocity "
      "(m/s)\",\"Direction (\xC2\xB0)\",\"Horizontal Accuracy (m)\",\"Vertical Accuracy (m)\"\n"
      "1.0,50.7780,6.0680,210.5,1.2,90,4.5,6\n2.0,50.7781,6.0681,210.7,1.3,91,4.0,6\n";
  return {{"Walk 2026-12-22/Accelerometer.csv", accel},
          {"Walk 2026-12-22/Gyroscope.csv", gyro},
          {"Walk 2026-12-22/Magnetometer.csv", field},
          {"Walk 2026-12-22/Location.csv", location},
          {"Walk 2026-12-22/meta/device.csv", "\"property\",\"value\"\n\"deviceModel\",\"Pixel 7\"\n"},
          {"Walk 2026-12-22/meta/time.csv",
           "\"event\",\"experiment time\",\"system time\",\"system time text\"\n"
           "\"START\",0.0,1766400000.0,\"2026-12-22 12:00:00.000 UTC+00:00\"\n"}};
}

TEST(Phyphox, ZipExportGivesSamplesAtAccelerometerTimesWithGyroAndFieldInterpolated) {
  // GIVEN the export as the app shares it (a deflated zip), on disk
  pdr::test::TempDir dir;
  const std::string path = (dir.path() / "walk.zip").string();
  std::ofstream(path, std::ios::binary) << pdr::test::make_zip(export_files(), true);
  // WHEN it is read
  const phyphox::Export e = phyphox::read_export(path);
  // THEN one sample per accelerometer row, times from the first one, in m/s^2 as written
  ASSERT_EQ(e.recording.samples.size(), 200u);
  EXPECT_TRUE(e.recording.has_gyro);
  const pdr::ImuSample& s = e.recording.samples[37];
  EXPECT_EQ(s.t_us, 370000);
  EXPECT_NEAR(s.accel_mps2.x, 3.7, 1e-9);
  EXPECT_NEAR(s.accel_mps2.z, 9.81, 1e-9);
  // AND the gyro is interpolated to t = 0.87 s on its ramp (0.01 rad/s per 0.02 s from 0.48 s)
  EXPECT_NEAR(s.gyro_radps.x, 0.01 * (0.87 - 0.48) / 0.02, 1e-6);
  EXPECT_NEAR(s.gyro_radps.y, 0.5, 1e-9);
  EXPECT_TRUE(s.has_mag);
  EXPECT_NEAR(s.mag_uT.z, -40.0, 1e-9);
  // AND the location fixes share the samples' time base; the device model is read
  ASSERT_EQ(e.locations.size(), 2u);
  EXPECT_NEAR(e.locations[0].t_s, 0.5, 1e-9);
  EXPECT_NEAR(e.locations[1].latitude_deg, 50.7781, 1e-9);
  EXPECT_NEAR(e.locations[1].horizontal_accuracy_m, 4.0, 1e-9);
  EXPECT_EQ(e.device_model, "Pixel 7");
}

TEST(Phyphox, UnzippedFolderReadsTheSame) {
  pdr::test::TempDir dir;
  for (const auto& [name, text] : export_files()) {
    const auto file = dir.path() / name;
    std::filesystem::create_directories(file.parent_path());
    std::ofstream(file, std::ios::binary) << text;
  }
  const phyphox::Export e = phyphox::read_export(dir.path().string());
  EXPECT_EQ(e.recording.samples.size(), 200u);
  EXPECT_EQ(e.device_model, "Pixel 7");
}

TEST(Phyphox, SemicolonAndTabDialectsWithDecimalCommaReadAsTheCommaOne) {
  const std::string comma = std::string(kAccelHeader) + "0.0,1.5,-2.25,9.75\n0.01,1.5,-2.25,9.75\n";
  const std::string semicolon =
      "\"Time (s)\";\"Acceleration x (m/s^2)\";\"Acceleration y (m/s^2)\";\"Acceleration z "
      "(m/s^2)\"\n0,0;1,5;-2,25;9,75\n0,01;1,5;-2,25;9,75\n";
  const std::string tab =
      "\"Time (s)\"\t\"Acceleration x (m/s^2)\"\t\"Acceleration y (m/s^2)\"\t\"Acceleration z "
      "(m/s^2)\"\r\n0.0\t1.5\t-2.25\t9.75\r\n0.01\t1.5\t-2.25\t9.75\r\n";
  for (const std::string& text : {comma, semicolon, tab}) {
    const phyphox::Export e = phyphox::parse_csv("Raw Data.csv", text);
    ASSERT_EQ(e.recording.samples.size(), 2u) << text;
    EXPECT_EQ(e.recording.samples[1].t_us, 10000) << text;
    EXPECT_DOUBLE_EQ(e.recording.samples[1].accel_mps2.y, -2.25) << text;
    // An accelerometer-only export: no gyroscope (the hand-held estimator still counts steps)
    EXPECT_FALSE(e.recording.has_gyro);
  }
}

std::string error_of(const std::map<std::string, std::string>& files) {
  try {
    phyphox::parse_export(files);
  } catch (const RecordingError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Phyphox, AccelerationWithoutGIsRefusedWithTheReason) {
  const std::string linear =
      "\"Time (s)\",\"Linear Acceleration x (m/s^2)\",\"Linear Acceleration y (m/s^2)\","
      "\"Linear Acceleration z (m/s^2)\"\n0,0,0,0\n";
  const std::string message = error_of({{"Raw Data.csv", linear}});
  EXPECT_NE(message.find("without g"), std::string::npos) << message;
}

TEST(Phyphox, MalformedRowNamesTheFileAndLine) {
  const std::string text = std::string(kAccelHeader) + "0,1,2,3\n0.01,1,x,3\n";
  const std::string message = error_of({{"Accelerometer.csv", text}});
  EXPECT_NE(message.find("Accelerometer.csv: line 3: not a number"), std::string::npos) << message;
  const std::string short_row = std::string(kAccelHeader) + "0,1,2\n";
  EXPECT_NE(error_of({{"Accelerometer.csv", short_row}}).find("line 2: wrong number of fields"),
            std::string::npos);
  const std::string backwards = std::string(kAccelHeader) + "0.02,1,2,3\n0.01,1,2,3\n";
  EXPECT_NE(error_of({{"Accelerometer.csv", backwards}}).find("time goes backwards"),
            std::string::npos);
  EXPECT_NE(error_of({{"Light.csv", "\"Time (s)\",\"Illuminance (lx)\"\n0,1\n"}})
                .find("no accelerometer table"),
            std::string::npos);
}

TEST(Phyphox, AccelerometerReadingsOutsideTheGyroscopeAreDroppedAndCounted) {
  // GIVEN a gyroscope that starts 0.3 s after the accelerometer
  std::string accel = kAccelHeader;
  for (int k = 0; k < 100; ++k) accel += row(k * 0.01, 0.0, 0.0, 9.81);
  std::string gyro = kGyroHeader;
  for (int k = 0; k < 40; ++k) gyro += row(0.3 + k * 0.02, 0.0, 0.0, 0.0);
  const phyphox::Export e = phyphox::parse_export({{"Accelerometer.csv", accel}, {"Gyroscope.csv", gyro}});
  // THEN the first 30 readings (no rate to pair with) are dropped, the rest kept from t = 0
  EXPECT_EQ(e.dropped_without_gyro, 30u);
  ASSERT_EQ(e.recording.samples.size(), 70u);
  EXPECT_EQ(e.recording.samples.front().t_us, 0);
}

}  // namespace
