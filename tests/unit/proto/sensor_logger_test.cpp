// Sensor Logger: push bodies and exports written here from the app's documented formats
// (awesome-sensor-logger PUSHING.md, UNITS.md, COORDINATES.md), decoded and assembled into
// ImuSamples; out-of-order, duplicated, late and truncated messages; iOS and Android frames.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "pdr/proto/sensor_logger.h"
#include "pdr/proto/zip_archive.h"
#include "pdr/sim/handheld_walk.h"
#include "pdr/track/track.h"
#include "sensor_logger_files.h"

namespace {

namespace fs = std::filesystem;
namespace sl = pdr::proto::sensor_logger;
using pdr::test::make_zip;
using pdr::Vec3;
using pdr::proto::ErrorCode;

constexpr std::int64_t kEpoch_ns = 1698501144401773000;  // the docs' example time
constexpr double kG = sl::kStandardGravity_mps2;

std::string number(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

std::string entry(const std::string& name, std::int64_t t_ns, const Vec3& v) {
  return "{\"name\":\"" + name + "\",\"time\":" + std::to_string(t_ns) + ",\"values\":{\"z\":" +
         number(v.z) + ",\"y\":" + number(v.y) + ",\"x\":" + number(v.x) + "},\"accuracy\":3}";
}

std::string body(std::int64_t id, const std::vector<std::string>& entries) {
  std::string out = "{\"messageId\":" + std::to_string(id) +
                    ",\"sessionId\":\"5d3c0a1e-session\",\"deviceId\":\"a1b2-device\",\"payload\":[";
  for (std::size_t i = 0; i < entries.size(); ++i) out += (i ? "," : "") + entries[i];
  return out + "]}";
}

// A phone walking in a made-up way: specific force and rate change smoothly with time.
Vec3 true_force(double t) { return {0.3 * std::sin(3 * t), 0.2 * std::cos(2 * t), 9.7 + 0.5 * std::sin(5 * t)}; }
Vec3 true_gravity(double t) { return {0.1 * std::sin(t), 0.0, 9.80665 - 0.01 * std::sin(t)}; }
Vec3 true_gyro(double t) { return {0.1 * t, -0.05 * t, 0.02}; }  // linear: exact interpolation

Vec3 minus(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 neg(const Vec3& a) { return {-a.x, -a.y, -a.z}; }

enum class Phone { android, ios_raw };

// One push message per second of 100 Hz accelerometer+gravity, gyroscope 3 ms later, and a
// location entry pdr skips. iOS without standardisation reports both with the opposite sign.
std::vector<std::string> phone_messages(int seconds, Phone phone) {
  std::vector<std::string> messages;
  for (int m = 0; m < seconds; ++m) {
    std::vector<std::string> entries;
    for (int k = 0; k < 100; ++k) {
      const std::int64_t t_ns = kEpoch_ns + (m * 100 + k) * 10'000'000LL;
      const double t = static_cast<double>(t_ns - kEpoch_ns) * 1e-9;
      const Vec3 linear = minus(true_force(t), true_gravity(t));
      entries.push_back(entry("accelerometer", t_ns, phone == Phone::ios_raw ? neg(linear) : linear));
      entries.push_back(entry("gravity", t_ns, phone == Phone::ios_raw ? neg(true_gravity(t)) : true_gravity(t)));
      entries.push_back(entry("gyroscope", t_ns + 3'000'000, true_gyro(t + 0.003)));
    }
    entries.push_back("{\"name\":\"location\",\"time\":" + std::to_string(kEpoch_ns + m * 1'000'000'000LL) +
                      ",\"values\":{\"latitude\":51.5,\"longitude\":-0.1,\"altitude\":20}}");
    messages.push_back(body(m, entries));
  }
  return messages;
}

std::vector<pdr::ImuSample> assemble(const std::vector<std::string>& bodies, sl::AssemblerSettings settings,
                                     sl::AssemblerDiagnostics* diagnostics = nullptr) {
  sl::Assembler assembler(settings);
  std::vector<pdr::ImuSample> samples;
  for (const std::string& b : bodies) {
    const auto message = sl::decode_push(b);
    EXPECT_TRUE(message.ok()) << (message.ok() ? "" : message.error().message);
    if (!message.ok()) continue;
    assembler.add(message.value());
    for (const auto& s : assembler.take_ready()) samples.push_back(s);
  }
  for (const auto& s : assembler.flush()) samples.push_back(s);
  if (diagnostics) *diagnostics = assembler.diagnostics();
  return samples;
}

void expect_near(const Vec3& a, const Vec3& b, double tolerance, const std::string& what) {
  EXPECT_NEAR(a.x, b.x, tolerance) << what;
  EXPECT_NEAR(a.y, b.y, tolerance) << what;
  EXPECT_NEAR(a.z, b.z, tolerance) << what;
}

// ---- decoding ------------------------------------------------------------------------------

TEST(SensorLoggerPush, DecodesTheDocumentedSchema) {
  const std::string text = body(7, {entry("accelerometer", kEpoch_ns, {0.06, -0.001, -0.10}),
                                    entry("Gyroscope", kEpoch_ns + 5, {0.1, 0.2, 0.3}),
                                    "{\"name\":\"battery\",\"time\":1698501144401773000,"
                                    "\"values\":{\"batteryLevel\":0.5}}"});
  const auto message = sl::decode_push(text);
  ASSERT_TRUE(message.ok()) << message.error().message;
  EXPECT_EQ(message.value().message_id, 7);
  EXPECT_EQ(message.value().session_id, "5d3c0a1e-session");
  EXPECT_EQ(message.value().device_id, "a1b2-device");
  ASSERT_EQ(message.value().readings.size(), 2u);
  EXPECT_EQ(message.value().skipped_entries, 1u);
  EXPECT_EQ(message.value().readings[1].sensor, sl::Sensor::gyroscope);
  EXPECT_EQ(message.value().readings[1].t_ns, kEpoch_ns + 5);
  EXPECT_DOUBLE_EQ(message.value().readings[0].xyz.x, 0.06);
  EXPECT_DOUBLE_EQ(message.value().readings[0].xyz.z, -0.10);
}

TEST(SensorLoggerPush, TruncatedAndMalformedBodiesAreClearErrors) {
  const std::string good = body(1, {entry("accelerometer", kEpoch_ns, {1, 2, 3})});
  struct Case { std::string text; ErrorCode code; std::string says; };
  const std::vector<Case> cases = {
      {good.substr(0, good.size() / 2), ErrorCode::malformed_json, "cut short"},
      {good.substr(0, good.size() - 1), ErrorCode::malformed_json, "cut short"},
      {"", ErrorCode::malformed_json, "JSON"},
      {"[1,2]", ErrorCode::malformed_json, "JSON"},
      {"{\"sessionId\":\"s\",\"deviceId\":\"d\",\"payload\":[]}", ErrorCode::missing_field, "messageId"},
      {"{\"messageId\":1,\"sessionId\":\"s\",\"deviceId\":\"d\",\"payload\":{}}", ErrorCode::wrong_type, "payload"},
      {body(1, {"{\"name\":\"gyroscope\",\"values\":{\"x\":1,\"y\":2,\"z\":3}}"}), ErrorCode::missing_field, "payload[0]: no time"},
      {body(1, {"{\"name\":\"gyroscope\",\"time\":12,\"values\":{\"x\":1,\"y\":2,\"z\":3}}"}), ErrorCode::bad_number, "epoch"},
      {body(1, {"{\"name\":\"gyroscope\",\"time\":1698501144401773000,\"values\":{\"x\":1,\"y\":\"a\",\"z\":3}}"}), ErrorCode::wrong_type, "y"},
      {body(1, {"{\"name\":\"gyroscope\",\"time\":1698501144401773000,\"values\":{\"x\":1,\"z\":3}}"}), ErrorCode::missing_field, "no y"},
  };
  for (const Case& c : cases) {
    const auto message = sl::decode_push(c.text);
    ASSERT_FALSE(message.ok()) << c.text;
    EXPECT_EQ(message.error().code, c.code) << c.text << " -> " << message.error().message;
    EXPECT_NE(message.error().message.find(c.says), std::string::npos) << message.error().message;
  }
  sl::PushLimits tight;
  tight.max_body_bytes = 10;
  EXPECT_EQ(sl::decode_push(good, tight).error().code, ErrorCode::too_many_samples);
}

// ---- assembly ------------------------------------------------------------------------------

TEST(SensorLoggerAssembler, AndroidForceIsLinearPlusGravityAndGyroIsInterpolated) {
  sl::AssemblerDiagnostics d;
  const auto samples = assemble(phone_messages(3, Phone::android), {}, &d);
  // THEN one sample per accelerometer reading that has gyro readings around it (the first
  // accelerometer reading precedes the first gyro by 3 ms: within half the gap, nearest used)
  ASSERT_GE(samples.size(), 299u);
  EXPECT_EQ(d.source, sl::ForceSource::accelerometer_plus_gravity);
  for (std::size_t i = 1; i < samples.size(); ++i) {
    ASSERT_GT(samples[i].t_us, samples[i - 1].t_us);
    const double t = static_cast<double>(samples[i].t_us * 1000 - kEpoch_ns) * 1e-9;
    expect_near(samples[i].accel_mps2, true_force(t), 1e-9, "force at " + std::to_string(t));
    expect_near(samples[i].gyro_radps, true_gyro(t), 1e-9, "gyro at " + std::to_string(t));
  }
  EXPECT_EQ(samples.front().t_us, kEpoch_ns / 1000) << "epoch microseconds";
}

TEST(SensorLoggerAssembler, IosWithoutStandardisationIsFlippedToAndroidAxes) {
  // GIVEN the same motion as iOS reports it by default (inertial force: all signs flipped)
  sl::AssemblerSettings settings;
  settings.conventions = {sl::Platform::ios, false};
  const auto ios = assemble(phone_messages(2, Phone::ios_raw), settings);
  const auto android = assemble(phone_messages(2, Phone::android), {});
  // THEN the samples are Android's: +g along z when the phone lies screen up
  ASSERT_EQ(ios.size(), android.size());
  for (std::size_t i = 0; i < ios.size(); ++i) {
    expect_near(ios[i].accel_mps2, android[i].accel_mps2, 1e-12, "sample " + std::to_string(i));
  }
  EXPECT_GT(ios.front().accel_mps2.z, 9.0);
}

TEST(SensorLoggerAssembler, IosUncalibratedInGIsDetectedAndScaled) {
  // GIVEN an iPhone flat on a table, sending only its raw accelerometer (in g, inertial sign:
  // gravity reads -1 along z) and the gyroscope, platform not declared
  std::vector<std::string> entries;
  for (int k = 0; k < 50; ++k) {
    const std::int64_t t_ns = kEpoch_ns + k * 10'000'000LL;
    entries.push_back(entry("accelerometeruncalibrated", t_ns, {0.01, -0.02, -1.0}));
    entries.push_back(entry("gyroscope", t_ns, {0, 0, 0}));
  }
  sl::AssemblerDiagnostics d;
  const auto samples = assemble({body(0, entries)}, {}, &d);
  ASSERT_EQ(samples.size(), 50u);
  EXPECT_TRUE(d.ios_units_detected);
  EXPECT_EQ(d.conventions.platform, sl::Platform::ios);
  expect_near(samples[10].accel_mps2, {-0.01 * kG, 0.02 * kG, kG}, 1e-12, "flat iPhone");
}

TEST(SensorLoggerAssembler, AndroidTotalAccelerationIsTakenAsIs) {
  std::vector<std::string> entries;
  for (int k = 0; k < 20; ++k) {
    const std::int64_t t_ns = kEpoch_ns + k * 10'000'000LL;
    entries.push_back(entry("totalacceleration", t_ns, {0.1, 0.2, 9.8}));
    entries.push_back(entry("accelerometer", t_ns, {5, 5, 5}));  // ignored: total is raw
    entries.push_back(entry("gyroscope", t_ns, {0.5, 0, 0}));
  }
  sl::AssemblerDiagnostics d;
  const auto samples = assemble({body(0, entries)}, {}, &d);
  ASSERT_EQ(samples.size(), 20u);
  EXPECT_EQ(d.source, sl::ForceSource::total_acceleration);
  EXPECT_EQ(d.conventions.platform, sl::Platform::android);
  expect_near(samples[3].accel_mps2, {0.1, 0.2, 9.8}, 0.0, "raw");
}

TEST(SensorLoggerAssembler, OutOfOrderAndDuplicatedMessagesGiveTheInOrderSamples) {
  // GIVEN 10 one-second messages delivered shuffled (each at most 1 s late) with repeats
  const std::vector<std::string> in_order = phone_messages(10, Phone::android);
  std::vector<std::string> shuffled;
  for (std::size_t i = 0; i + 1 < in_order.size(); i += 2) {
    shuffled.push_back(in_order[i + 1]);
    shuffled.push_back(in_order[i]);
    shuffled.push_back(in_order[i]);  // the app retried, or the network duplicated it
  }
  sl::AssemblerDiagnostics d;
  const auto expected = assemble(in_order, {});
  const auto got = assemble(shuffled, {}, &d);
  // THEN the samples are exactly the in-order ones, and the repeats are counted, not used
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].t_us, expected[i].t_us) << i;
    expect_near(got[i].accel_mps2, expected[i].accel_mps2, 0.0, std::to_string(i));
  }
  EXPECT_EQ(d.duplicate_messages, 5u);
  EXPECT_EQ(d.late_readings, 0u);
}

TEST(SensorLoggerAssembler, MessagesLaterThanTheWindowAreDroppedAndCountedNotMisordered) {
  // GIVEN message 1 held back until after message 5 (3 s later than the 2 s window allows)
  std::vector<std::string> messages = phone_messages(6, Phone::android);
  std::vector<std::string> late = {messages[0], messages[2], messages[3], messages[4],
                                   messages[5], messages[1]};
  sl::AssemblerDiagnostics d;
  const auto samples = assemble(late, {}, &d);
  // THEN its readings are dropped (counted) and time still only goes forward
  EXPECT_EQ(d.late_readings, 300u);
  for (std::size_t i = 1; i < samples.size(); ++i) ASSERT_GT(samples[i].t_us, samples[i - 1].t_us);
  EXPECT_GT(samples.size(), 450u);
}

TEST(SensorLoggerAssembler, ATruncatedMessageIsRefusedWholeAndItsRetryIsTaken) {
  const std::vector<std::string> messages = phone_messages(3, Phone::android);
  sl::Assembler assembler;
  ASSERT_TRUE(sl::decode_push(messages[0]).ok());
  assembler.add(sl::decode_push(messages[0]).value());
  const auto cut = sl::decode_push(messages[1].substr(0, messages[1].size() * 2 / 3));
  ASSERT_FALSE(cut.ok());
  EXPECT_EQ(assembler.diagnostics().readings, 300u) << "nothing of the cut message was taken";
  assembler.add(sl::decode_push(messages[1]).value());
  assembler.add(sl::decode_push(messages[2]).value());
  const auto ready = assembler.take_ready();
  const auto rest = assembler.flush();
  EXPECT_EQ(ready.size() + rest.size(), 300u);
}

// ---- exports -------------------------------------------------------------------------------

class SensorLoggerExport : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pdr-sensor-logger-test-" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "2024-03-09_17-10-25");
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  fs::path folder() const { return dir_ / "2024-03-09_17-10-25"; }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(folder() / name, std::ios::binary) << text;
  }
  // The export's own column order: time,seconds_elapsed,z,y,x.
  static std::string csv(const std::vector<pdr::ImuSample>& samples, bool force, Phone phone,
                         bool gravity_part) {
    std::string out = "time,seconds_elapsed,z,y,x\n";
    const std::int64_t t0_ns = kEpoch_ns;
    for (const pdr::ImuSample& s : samples) {
      Vec3 v = force ? s.accel_mps2 : s.gyro_radps;
      if (force) {
        // split the specific force into "gravity" (a fixed 9.81 along z) and the rest
        const Vec3 g = {0.0, 0.0, 9.81};
        v = gravity_part ? g : minus(v, g);
        if (phone == Phone::ios_raw) v = neg(v);
      }
      const std::int64_t t_ns = t0_ns + s.t_us * 1000;
      out += std::to_string(t_ns) + "," + number(static_cast<double>(s.t_us) * 1e-6) + "," +
             number(v.z) + "," + number(v.y) + "," + number(v.x) + "\n";
    }
    return out;
  }
  void write_walk(const pdr::sim::HandheldWalk& walk, Phone phone) const {
    write("Accelerometer.csv", csv(walk.samples, true, phone, false));
    write("Gravity.csv", csv(walk.samples, true, phone, true));
    write("Gyroscope.csv", csv(walk.samples, false, phone, false));
    write("Metadata.csv",
          "version,device name,recording epoch time,recording time,recording timezone,platform,"
          "appVersion,device id,sensors,sampleRateMs,standardisation,platform version\n"
          "3,\"Kim's phone, blue\",1698501144401,2023-10-28_13-52-24,Europe/London," +
              std::string(phone == Phone::ios_raw ? "ios" : "android") +
              ",1.30,abc,Accelerometer|Gravity|Gyroscope,10|10|10,false,17\n");
    write("Location.csv", "time,seconds_elapsed,latitude,longitude\n1,0,51.5,-0.1\n");
  }
  fs::path dir_;
};

TEST_F(SensorLoggerExport, IosAndAndroidExportsOfOneWalkGiveTheSameSamples) {
  pdr::sim::HandheldWalkSettings settings;
  settings.legs_m = {10.0};
  settings.turns_rad = {};
  const pdr::sim::HandheldWalk walk = pdr::sim::simulate_handheld_walk(settings);
  write_walk(walk, Phone::ios_raw);
  const sl::Export ios = sl::read_export_folder(dir_.string());  // the outer folder works too
  write_walk(walk, Phone::android);
  const sl::Export android = sl::read_export_folder(folder().string());
  ASSERT_EQ(ios.recording.samples.size(), walk.samples.size());
  ASSERT_EQ(android.recording.samples.size(), walk.samples.size());
  EXPECT_EQ(ios.device_name, "Kim's phone, blue");
  EXPECT_EQ(ios.diagnostics.conventions.platform, sl::Platform::ios);
  EXPECT_EQ(ios.start_epoch_ns, kEpoch_ns);
  for (std::size_t i = 0; i < walk.samples.size(); i += 97) {
    EXPECT_EQ(ios.recording.samples[i].t_us, walk.samples[i].t_us - walk.samples[0].t_us);
    expect_near(ios.recording.samples[i].accel_mps2, walk.samples[i].accel_mps2, 1e-9, "ios");
    expect_near(android.recording.samples[i].accel_mps2, walk.samples[i].accel_mps2, 1e-9, "android");
    expect_near(ios.recording.samples[i].gyro_radps, walk.samples[i].gyro_radps, 1e-12, "gyro");
  }
}

TEST_F(SensorLoggerExport, PdrTrackReadsTheFolderAndCountsTheSteps) {
  pdr::sim::HandheldWalkSettings settings;
  const pdr::sim::HandheldWalk walk = pdr::sim::simulate_handheld_walk(settings);
  write_walk(walk, Phone::ios_raw);
  std::ostringstream out;
  std::ostringstream err;
  ASSERT_EQ(pdr::track::run({"--placement", "handheld", "--format", "sensor-logger",
                             folder().string()}, out, err), 0) << err.str();
  // THEN the summary's step count is the simulated one within 3 % (the hand-held target)
  const std::string summary = err.str();
  const std::size_t at = summary.find(" steps=");
  ASSERT_NE(at, std::string::npos) << summary;
  const double steps = std::stod(summary.substr(at + 7));
  EXPECT_NEAR(steps, walk.step_count, 0.03 * walk.step_count) << summary;
}

TEST_F(SensorLoggerExport, MalformedAndIncompleteExportsNameTheFileAndLine) {
  write("Accelerometer.csv", "time,seconds_elapsed,z,y,x\n1698501144401773000,0,1,2,3\n"
                             "1698501144411773000,0.01,1,2\n");
  write("Gravity.csv", "time,seconds_elapsed,z,y,x\n1698501144401773000,0,9.8,0,0\n");
  write("Gyroscope.csv", "time,seconds_elapsed,z,y,x\n1698501144401773000,0,0,0,0\n");
  try {
    sl::read_export_folder(folder().string());
    FAIL() << "no error";
  } catch (const pdr::proto::RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find("Accelerometer.csv:3"), std::string::npos) << e.what();
  }
  fs::remove(folder() / "Gyroscope.csv");
  write("Accelerometer.csv", "time,seconds_elapsed,z,y,x\n1698501144401773000,0,1,2,3\n");
  try {
    sl::read_export_folder(folder().string());
    FAIL() << "no error";
  } catch (const pdr::proto::RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find("needs Gyroscope.csv"), std::string::npos) << e.what();
  }
  std::ostringstream out;
  std::ostringstream err;
  EXPECT_EQ(pdr::track::run({"--format", "sensor-logger", (dir_ / "missing").string()}, out, err),
            pdr::track::kExitBadInput);
  EXPECT_NE(err.str().find("cannot open"), std::string::npos) << err.str();
}

TEST_F(SensorLoggerExport, DuplicatedRowsAreIgnored) {
  const std::string rows = "1698501144401773000,0,9.8,0,0\n1698501144411773000,0.01,9.8,0,0\n";
  write("TotalAcceleration.csv", "time,seconds_elapsed,z,y,x\n" + rows + rows);
  write("Gyroscope.csv", "time,seconds_elapsed,z,y,x\n" + rows);
  const sl::Export e = sl::read_export_folder(folder().string());
  EXPECT_EQ(e.recording.samples.size(), 2u);
  EXPECT_EQ(e.diagnostics.duplicate_readings, 2u);
  EXPECT_EQ(e.recording.samples[1].t_us, 10000);
}


// ---- zip exports ---------------------------------------------------------------------------

std::map<std::string, std::string> small_export() {
  std::string accel = "time,seconds_elapsed,z,y,x\n";
  std::string gyro = accel;
  for (int k = 0; k < 200; ++k) {
    const std::string t = std::to_string(kEpoch_ns + k * 10'000'000LL) + "," + number(k * 0.01);
    accel += t + ",9.8,0.1,0.2\n";
    gyro += t + ",0.03,0.02,0.01\n";
  }
  return {{"rec/TotalAcceleration.csv", accel}, {"rec/Gyroscope.csv", gyro},
          {"rec/Metadata.csv", "version,device name,platform,standardisation\n3,Pixel,android,false\n"},
          {"__MACOSX/rec/._Gyroscope.csv", std::string("\x00\x05\x16\x07binary", 10)}};
}

TEST(SensorLoggerZip, DeflateAndStoredExportsReadLikeTheFolder) {
  for (const bool deflated : {true, false}) {
    const std::string zip = make_zip(small_export(), deflated);
    ASSERT_TRUE(pdr::proto::looks_like_zip(zip));
    const sl::Export e = sl::parse_export_zip(zip);
    ASSERT_EQ(e.recording.samples.size(), 200u) << "deflated " << deflated;
    EXPECT_EQ(e.device_name, "Pixel");
    expect_near(e.recording.samples[7].accel_mps2, {0.2, 0.1, 9.8}, 0.0, "x,y,z from z,y,x columns");
    expect_near(e.recording.samples[7].gyro_radps, {0.01, 0.02, 0.03}, 0.0, "gyro");
    EXPECT_EQ(e.recording.samples[7].t_us, 70000);
  }
}

TEST(SensorLoggerZip, CorruptOrCutZipsAreClearErrors) {
  std::string zip = make_zip(small_export(), true);
  EXPECT_THROW(pdr::proto::read_zip(zip.substr(0, zip.size() / 2)), pdr::proto::ZipError);
  std::string flipped = zip;
  flipped[60] = static_cast<char>(flipped[60] ^ 0x55);  // inside the first entry's data
  try {
    pdr::proto::read_zip(flipped);
    FAIL() << "no error";
  } catch (const pdr::proto::ZipError& e) {
    EXPECT_NE(std::string(e.what()).find("zip: "), std::string::npos) << e.what();
  }
  EXPECT_THROW(pdr::proto::read_zip(zip, 100), pdr::proto::ZipError) << "unpacked-size bound";
  EXPECT_THROW(sl::parse_export_zip("not a zip at all, just text"), pdr::proto::RecordingError);
}

}  // namespace
