// Hostile input for the parsers behind uploads and the Sensor Logger push (`POST /v1/recordings`,
// `pdr-track FILE`, the push endpoint): random bytes and mutations of valid inputs, with a fixed
// seed. Each parser may only succeed or fail in the way its header documents (RecordingError,
// ZipError, an error result): anything else escaping (std::out_of_range, std::length_error,
// bad_alloc from a size read out of the input) is a bug the REST layer would turn into a 500.
// ASan/UBSan builds (`ci-sanitize` preset) make "does not crash" strict as well.
#include <gtest/gtest.h>

#include <cstdint>
#include <functional>
#include <iostream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "pdr/proto/pedometer_log.h"
#include "pdr/proto/recording_csv.h"
#include "pdr/proto/sensor_logger.h"
#include "pdr/proto/zip_archive.h"
#include "sensor_logger_files.h"

namespace {

namespace sl = pdr::proto::sensor_logger;

std::vector<pdr::ImuSample> still_samples(int count) {
  std::vector<pdr::ImuSample> samples(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) {
    pdr::ImuSample& s = samples[static_cast<std::size_t>(k)];
    s.t_us = k * 10'000;
    s.accel_mps2 = {0.01 * k, 0.1, 9.8};
    s.gyro_radps = {0.001, -0.002, 0.003 * k};
  }
  return samples;
}

/// Mutates `input` in place with 1-4 random edits: overwrite, erase, insert, cut. Digits and
/// separators are favoured so that text inputs keep parsing far enough to reach deep paths.
void mutate(std::string& input, std::mt19937_64& rng) {
  static const std::string kInteresting = "0123456789-+.,eE \n\r\t\"{}[]:nN\xff";
  const std::size_t edits = 1 + rng() % 4;
  for (std::size_t e = 0; e < edits && !input.empty(); ++e) {
    const std::size_t at = rng() % input.size();
    const char c = rng() % 2 ? kInteresting[rng() % kInteresting.size()] : static_cast<char>(rng());
    switch (rng() % 5) {
      case 0: input[at] = c; break;
      case 1: input.erase(at, 1 + rng() % 16); break;
      case 2: input.insert(at, 1 + rng() % 3, c); break;
      case 3: input.resize(at); break;
      default: input.insert(at, input.substr(rng() % input.size(), 1 + rng() % 32)); break;  // repeat
    }
  }
}

/// Runs `parse` on `iterations` inputs: a third random bytes, the rest mutated seeds. Returns
/// how many parses succeeded; `parse` itself returns false for a documented failure and throws
/// nothing else (the loop reports any other exception as a test failure, with the input size).
std::size_t fuzz(const std::vector<std::string>& seeds, int iterations, std::uint64_t seed,
                 const std::function<bool(const std::string&)>& parse) {
  std::mt19937_64 rng(seed);
  std::size_t ok = 0;
  for (int iteration = 0; iteration < iterations; ++iteration) {
    std::string input;
    if (iteration % 3 == 0) {
      input.resize(rng() % 300);
      for (char& c : input) c = static_cast<char>(rng());
    } else {
      input = seeds[rng() % seeds.size()];
      mutate(input, rng);
    }
    try {
      ok += parse(input) ? 1 : 0;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "iteration " << iteration << " (" << input.size()
                    << " bytes): undocumented exception: " << e.what();
      return ok;
    }
  }
  return ok;
}

TEST(UploadFuzz, RecordingCsvOnlyEverFailsWithRecordingError) {
  std::string csv = "t,ax,ay,az,gx,gy,gz,mx,my,mz,px,py,pz\n";
  for (int k = 0; k < 20; ++k) {
    csv += std::to_string(k * 0.01) + ",0.1,0.2,9.8,0.001,0.002,0.003,20,-5,40,0,0," +
           std::to_string(k * 0.001) + "\n";
  }
  const std::vector<std::string> seeds{csv, "t,ax,ay,az,gx,gy,gz\n0,0,0,9.8,0,0,0\n0.01,0,0,9.8,0,0,0\n"};
  ASSERT_NO_THROW(pdr::proto::parse_recording_csv(seeds[0]));  // the seeds are valid
  const std::size_t ok = fuzz(seeds, 20000, 20261215, [](const std::string& text) {
    try {
      const pdr::proto::Recording r = pdr::proto::parse_recording_csv(text);
      for (const pdr::ImuSample& s : r.samples) {
        // A recording that parses is one the estimator may take: finite, time never backwards.
        if (!pdr::is_finite(s.accel_mps2) || !pdr::is_finite(s.gyro_radps)) {
          ADD_FAILURE() << "a non-finite sample was accepted";
        }
      }
      for (std::size_t i = 1; i < r.samples.size(); ++i) {
        if (r.samples[i].t_us < r.samples[i - 1].t_us) ADD_FAILURE() << "time went backwards";
      }
      return true;
    } catch (const pdr::proto::RecordingError&) {
      return false;
    }
  });
  std::cout << "recording csv: " << ok << " of 20000 mutated inputs parsed\n";
}

TEST(UploadFuzz, PedometerLogOnlyEverFailsWithRecordingError) {
  std::string log = "32 0.93\n";
  for (int k = 0; k < 30; ++k) {
    log += std::to_string(1500000000000LL + (k / 3) * 30) + " 0.1 " + std::to_string(9.5 + 0.01 * k) + " 0.3\n";
  }
  const std::vector<std::string> seeds{log};
  ASSERT_NO_THROW(pdr::proto::parse_pedometer_log(log));
  const std::size_t ok = fuzz(seeds, 20000, 7, [](const std::string& text) {
    try {
      pdr::proto::parse_pedometer_log(text);
      return true;
    } catch (const pdr::proto::RecordingError&) {
      return false;
    }
  });
  std::cout << "pedometer log: " << ok << " of 20000 mutated inputs parsed\n";
}

TEST(UploadFuzz, ZipReaderOnlyEverFailsWithZipError) {
  const auto files = pdr::test::sensor_logger_export(still_samples(40), "2023-10-28_13-52-24");
  const std::vector<std::string> seeds{pdr::test::make_zip(files, true), pdr::test::make_zip(files, false)};
  ASSERT_NO_THROW(pdr::proto::read_zip(seeds[0]));
  const std::size_t ok = fuzz(seeds, 20000, 99, [](const std::string& bytes) {
    try {
      pdr::proto::read_zip(bytes, std::size_t{4} << 20);  // the bound a server upload uses is larger
      return true;
    } catch (const pdr::proto::ZipError&) {
      return false;
    }
  });
  std::cout << "zip: " << ok << " of 20000 mutated archives read\n";
}

TEST(UploadFuzz, SensorLoggerExportZipOnlyEverFailsWithRecordingError) {
  const auto files = pdr::test::sensor_logger_export(still_samples(40), "2023-10-28_13-52-24");
  const std::vector<std::string> seeds{pdr::test::make_zip(files, false)};  // stored: CSV bytes mutable
  ASSERT_NO_THROW(sl::parse_export_zip(seeds[0]));
  const std::size_t ok = fuzz(seeds, 5000, 5, [](const std::string& bytes) {
    try {
      sl::parse_export_zip(bytes);
      return true;
    } catch (const pdr::proto::RecordingError&) {
      return false;
    }
  });
  std::cout << "sensor logger zip: " << ok << " of 5000 mutated exports parsed\n";
}

TEST(UploadFuzz, SensorLoggerExportCsvsOnlyEverFailWithRecordingError) {
  // The CSVs themselves mutated (a stored zip's CRC would refuse most edits before parsing).
  const auto files = pdr::test::sensor_logger_export(still_samples(40), "rec");
  std::mt19937_64 rng(11);
  int ok = 0;
  for (int iteration = 0; iteration < 6000; ++iteration) {
    auto mutated = files;
    auto entry = mutated.begin();
    std::advance(entry, static_cast<long>(rng() % mutated.size()));
    mutate(entry->second, rng);
    try {
      sl::parse_export(mutated);
      ++ok;
    } catch (const pdr::proto::RecordingError&) {
    } catch (const std::exception& e) {
      ADD_FAILURE() << "iteration " << iteration << " (" << entry->first
                    << "): undocumented exception: " << e.what();
      break;
    }
  }
  std::cout << "sensor logger csvs: " << ok << " of 6000 mutated exports parsed\n";
}

TEST(UploadFuzz, SensorLoggerPushNeverThrows) {
  const std::vector<std::string> seeds =
      pdr::test::sensor_logger_push_bodies(still_samples(6), 3, "session-1", "device-1");
  ASSERT_TRUE(sl::decode_push(seeds[0]).ok());
  const std::size_t ok = fuzz(seeds, 20000, 3, [](const std::string& body) {
    return sl::decode_push(body).ok();  // errors are results: any exception fails the loop
  });
  std::cout << "push: " << ok << " of 20000 mutated bodies decoded\n";
}

}  // namespace
