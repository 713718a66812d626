// The wire codec: golden bytes, round trips of every type, and every malformed input rejected
// with its reason.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "firmware/core/wire.hpp"

namespace cubexr::wire {
namespace {

std::vector<uint8_t> encode_vec(const Packet& p) {
  std::vector<uint8_t> buf(kMaxDatagram);
  const size_t n = encode(p, buf.data(), buf.size());
  buf.resize(n);
  return buf;
}

// Recomputes the trailing CRC after a test edits a datagram, so that the check under test is
// the one that fails.
void fix_crc(std::vector<uint8_t>& d) {
  const uint32_t crc = crc32(d.data(), d.size() - kCrcSize);
  for (size_t i = 0; i < 4; ++i) d[d.size() - 4 + i] = static_cast<uint8_t>(crc >> (8 * i));
}

TEST(Crc32, CheckValue) {
  // The standard check value of CRC-32/ISO-HDLC: crc("123456789") = 0xCBF43926.
  const char* s = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const uint8_t*>(s), 9), 0xCBF43926u);
  EXPECT_EQ(crc32(nullptr, 0), 0u);
}

TEST(WireGolden, Discover) {
  Packet p;
  p.header.type = Type::kDiscover;
  p.header.seq = 0x01020304;
  p.header.time_us = 0xA0B0C0D0;
  p.payload.discover.category = Category::kInstrumentedObject;
  const std::vector<uint8_t> expected_body = {
      'C', 'X', 0x01, 0x20, 0x00, 0x00, 0x01, 0x00,  // magic, version, type, flags, rsv, len
      0x04, 0x03, 0x02, 0x01,                        // seq, little-endian
      0xD0, 0xC0, 0xB0, 0xA0,                        // time_us
      0xF1};                                         // category C
  const std::vector<uint8_t> d = encode_vec(p);
  ASSERT_EQ(d.size(), expected_body.size() + 4);
  EXPECT_TRUE(std::equal(expected_body.begin(), expected_body.end(), d.begin()));
  const uint32_t crc = crc32(expected_body.data(), expected_body.size());
  EXPECT_EQ(d[17], static_cast<uint8_t>(crc));
  EXPECT_EQ(d[20], static_cast<uint8_t>(crc >> 24));
}

TEST(WireGolden, ImuBatchLayout) {
  Packet p;
  p.header.type = Type::kImuBatch;
  p.header.seq = 7;
  p.payload.imu.count = 1;
  ImuSample& s = p.payload.imu.samples[0];
  s.t_us = 0x11223344;
  s.acc[0] = 1;
  s.acc[1] = -1;
  s.acc[2] = 0x1234;
  s.gyr[0] = -32768;
  s.gyr[1] = 32767;
  s.gyr[2] = 2;
  s.mag[0] = 3;
  s.mag[1] = 4;
  s.mag[2] = 5;
  s.temp_raw = -2;
  s.flags = kImuMagValid | kImuTempValid;
  const std::vector<uint8_t> d = encode_vec(p);
  ASSERT_EQ(d.size(), kHeaderSize + 2 + kImuSampleSize + kCrcSize);
  EXPECT_EQ(d[4], kFlagFromDevice);  // set by encode for device packets
  EXPECT_EQ(d[6], 2 + kImuSampleSize);
  const std::vector<uint8_t> expected_payload = {
      0x01, 0x00,                          // count, reserved
      0x44, 0x33, 0x22, 0x11,              // t_us
      0x01, 0x00, 0xFF, 0xFF, 0x34, 0x12,  // acc
      0x00, 0x80, 0xFF, 0x7F, 0x02, 0x00,  // gyr
      0x03, 0x00, 0x04, 0x00, 0x05, 0x00,  // mag
      0xFE, 0xFF,                          // temp
      0x03, 0x00};                         // flags, reserved
  EXPECT_TRUE(std::equal(expected_payload.begin(), expected_payload.end(), d.begin() + 16));
}

Packet make(Type t) {
  Packet p;
  p.header.type = t;
  p.header.seq = 42;
  p.header.time_us = 123456;
  return p;
}

// One valid packet of every type, with non-default fields.
std::vector<Packet> all_packets() {
  std::vector<Packet> v;
  for (Type t : {Type::kTerminate, Type::kHalt, Type::kKeepalive}) v.push_back(make(t));
  Packet p = make(Type::kDiscover);
  p.payload.discover.category = Category::kHandTracker;
  v.push_back(p);
  p = make(Type::kCheck);
  p.payload.check.flags = kCheckCalibrate;
  v.push_back(p);
  for (Type t : {Type::kStartNormal, Type::kStartExtended, Type::kStartDebug}) {
    p = make(t);
    p.payload.start.imu_batch = 8;
    v.push_back(p);
  }
  p = make(Type::kPing);
  p.payload.ping.host_time_ns = 0x0123456789ABCDEFull;
  v.push_back(p);
  p = make(Type::kCalibrate);
  p.payload.calibrate.kind = CalibrationKind::kForceZero;
  p.payload.calibrate.duration_ms = 1500;
  v.push_back(p);
  p = make(Type::kHello);
  Hello& h = p.payload.hello;
  h = Hello{};
  h.device_id = 0x24A160112233ull;
  h.boot_id = 0xDEADBEEF;
  h.category = Category::kInstrumentedObject;
  h.state = SessionState::kStreamingDebug;
  h.fw_major = 1;
  h.fw_minor = 2;
  h.fw_patch = 3;
  h.faults = kFaultMagMissing;
  h.accel_fs_g = 8;
  h.gyro_fs_dps = 2000;
  h.mag_lsb_nT = 150;
  h.imu_rate_hz = 1000;
  h.mag_rate_hz = 100;
  h.force_rate_hz = 100;
  h.imu_batch = 4;
  h.force_channels = 3;
  h.adc_full_scale_mv = 3200;
  h.adc_max_count = 1023;
  h.supply_mv = 3300;
  h.divider_ohm = 10000;
  h.capabilities = kCapAccel | kCapGyro | kCapForce;
  std::memcpy(h.name, "cube-one", 8);
  v.push_back(p);
  p = make(Type::kAck);
  p.payload.ack.command = Type::kStartNormal;
  p.payload.ack.state = SessionState::kStreamingNormal;
  v.push_back(p);
  p = make(Type::kReject);
  p.payload.reject.command = Type::kCheck;
  p.payload.reject.reason = RejectReason::kBoundToOtherHost;
  v.push_back(p);
  p = make(Type::kImuBatch);
  p.payload.imu.count = static_cast<uint8_t>(kMaxImuBatch);
  for (size_t i = 0; i < kMaxImuBatch; ++i) {
    ImuSample& s = p.payload.imu.samples[i];
    s.t_us = static_cast<uint32_t>(1000 * i);
    for (int k = 0; k < 3; ++k) {
      s.acc[k] = static_cast<int16_t>(100 * k - 7 * static_cast<int>(i));
      s.gyr[k] = static_cast<int16_t>(-50 * k + static_cast<int>(i));
      s.mag[k] = static_cast<int16_t>(300 + k);
    }
    s.temp_raw = 1234;
    s.flags = static_cast<uint8_t>(i % 2 ? kImuMagValid : 0);
  }
  v.push_back(p);
  p = make(Type::kForceBatch);
  p.payload.force.count = 5;
  for (uint8_t i = 0; i < 5; ++i) {
    p.payload.force.readings[i] = {static_cast<uint32_t>(3333u * i), static_cast<uint8_t>(i % 4),
                                   static_cast<uint16_t>(200 + i)};
  }
  v.push_back(p);
  p = make(Type::kStatus);
  p.payload.status = Status{3900, -61, SessionState::kHalted, kFaultI2c, 99000, 1, 2, 3, 4, 5};
  v.push_back(p);
  p = make(Type::kError);
  p.payload.error = Error{};
  p.payload.error.code = ErrorCode::kImuMissing;
  p.payload.error.detail = 0x00;
  std::strncpy(p.payload.error.text, "WHO_AM_I read 0x00", kErrorTextLen);
  v.push_back(p);
  p = make(Type::kPong);
  p.payload.pong = Pong{77, 88};
  v.push_back(p);
  p = make(Type::kCalibrationProgress);
  p.payload.calibration = CalibrationProgress{CalibrationKind::kGyroBias,
                                              CalibrationState::kDone, 100, {0.01f, -0.02f, 0.5f},
                                              0.001f};
  v.push_back(p);
  p = make(Type::kDebug);
  p.payload.debug = Debug{900, 120, 140, 300, 2048};
  v.push_back(p);
  return v;
}

TEST(WireRoundTrip, EveryTypeReencodesToTheSameBytes) {
  for (const Packet& p : all_packets()) {
    SCOPED_TRACE(static_cast<int>(p.header.type));
    const std::vector<uint8_t> d = encode_vec(p);
    ASSERT_FALSE(d.empty());
    Packet q;
    ASSERT_EQ(decode(d.data(), d.size(), &q), DecodeError::kOk);
    EXPECT_EQ(q.header.type, p.header.type);
    EXPECT_EQ(q.header.seq, 42u);
    EXPECT_EQ(q.header.time_us, 123456u);
    EXPECT_EQ(encode_vec(q), d);
  }
}

TEST(WireRoundTrip, FieldsSurvive) {
  const std::vector<Packet> v = all_packets();
  for (const Packet& p : v) {
    const std::vector<uint8_t> d = encode_vec(p);
    Packet q;
    ASSERT_EQ(decode(d.data(), d.size(), &q), DecodeError::kOk);
    if (p.header.type == Type::kHello) {
      EXPECT_EQ(q.payload.hello.device_id, 0x24A160112233ull);
      EXPECT_EQ(q.payload.hello.gyro_fs_dps, 2000);
      EXPECT_EQ(q.payload.hello.divider_ohm, 10000u);
      EXPECT_EQ(std::string(q.payload.hello.name, 8), "cube-one");
    } else if (p.header.type == Type::kImuBatch) {
      EXPECT_EQ(q.payload.imu.count, kMaxImuBatch);
      EXPECT_EQ(q.payload.imu.samples[31].acc[2], 200 - 7 * 31);
      EXPECT_EQ(q.payload.imu.samples[31].flags, kImuMagValid);
    } else if (p.header.type == Type::kCalibrationProgress) {
      EXPECT_FLOAT_EQ(q.payload.calibration.values[1], -0.02f);
    } else if (p.header.type == Type::kStatus) {
      EXPECT_EQ(q.payload.status.rssi_dbm, -61);
      EXPECT_EQ(q.payload.status.rx_malformed, 5u);
    }
  }
}

TEST(WireEncode, RefusesWhatCannotBeSent) {
  Packet p = make(Type::kImuBatch);
  p.payload.imu.count = kMaxImuBatch + 1;
  uint8_t buf[kMaxDatagram];
  EXPECT_EQ(encode(p, buf, sizeof buf), 0u);
  p.payload.imu.count = 2;
  EXPECT_EQ(encode(p, buf, 20), 0u);  // capacity too small
  p.header.type = static_cast<Type>(0x55);
  EXPECT_EQ(encode(p, buf, sizeof buf), 0u);
}

class WireMalformed : public ::testing::Test {
 protected:
  std::vector<uint8_t> valid() {
    Packet p = make(Type::kForceBatch);
    p.payload.force.count = 2;
    p.payload.force.readings[0] = {1, 0, 10};
    p.payload.force.readings[1] = {2, 1, 20};
    return encode_vec(p);
  }
  DecodeError decode_vec(const std::vector<uint8_t>& d) {
    Packet q;
    const DecodeError e = decode(d.data(), d.size(), &q);
    stats.count(e);
    return e;
  }
  DecodeStats stats;
};

TEST_F(WireMalformed, Truncated) {
  std::vector<uint8_t> d = valid();
  for (size_t n = 0; n < kHeaderSize + kCrcSize; ++n) {
    EXPECT_EQ(decode_vec(std::vector<uint8_t>(d.begin(), d.begin() + n)), DecodeError::kTruncated);
  }
  // Cut inside the payload: the header's length now lies.
  d.erase(d.end() - 3, d.end());
  EXPECT_EQ(decode_vec(d), DecodeError::kLengthMismatch);
}

TEST_F(WireMalformed, Oversize) {
  std::vector<uint8_t> d(kMaxDatagram + 1, 0);
  EXPECT_EQ(decode_vec(d), DecodeError::kOversize);
}

TEST_F(WireMalformed, BadMagicAndVersion) {
  std::vector<uint8_t> d = valid();
  d[0] = 'X';
  fix_crc(d);
  EXPECT_EQ(decode_vec(d), DecodeError::kBadMagic);
  d = valid();
  d[2] = 2;
  fix_crc(d);
  EXPECT_EQ(decode_vec(d), DecodeError::kBadVersion);
}

TEST_F(WireMalformed, BadCrcEveryByte) {
  const std::vector<uint8_t> good = valid();
  for (size_t i = 16; i < good.size(); ++i) {
    std::vector<uint8_t> d = good;
    d[i] ^= 0x10;
    EXPECT_EQ(decode_vec(d), DecodeError::kBadCrc) << "byte " << i;
  }
}

TEST_F(WireMalformed, UnknownType) {
  std::vector<uint8_t> d = valid();
  d[3] = 0x99;
  fix_crc(d);
  EXPECT_EQ(decode_vec(d), DecodeError::kUnknownType);
}

TEST_F(WireMalformed, LengthFieldsThatLie) {
  std::vector<uint8_t> d = valid();
  d[6] = static_cast<uint8_t>(d[6] + 1);  // header says one byte more than there is
  fix_crc(d);
  EXPECT_EQ(decode_vec(d), DecodeError::kLengthMismatch);

  d = valid();
  d[16] = 3;  // count says three readings, the payload holds two
  fix_crc(d);
  EXPECT_EQ(decode_vec(d), DecodeError::kBadPayloadLength);

  // A fixed-size type with the wrong payload length (consistent header, wrong size).
  Packet p = make(Type::kPing);
  d = encode_vec(p);
  d.insert(d.end() - 4, 0x00);
  d[6] = 9;
  fix_crc(d);
  EXPECT_EQ(decode_vec(d), DecodeError::kBadPayloadLength);
}

TEST_F(WireMalformed, FieldsOutOfRange) {
  std::vector<uint8_t> d = valid();
  d[16 + 2 + 4] = 7;  // channel 7 does not exist
  fix_crc(d);
  EXPECT_EQ(decode_vec(d), DecodeError::kBadField);

  d = valid();
  d[4] = 0;  // a device packet without the from-device flag
  fix_crc(d);
  EXPECT_EQ(decode_vec(d), DecodeError::kBadField);

  Packet p = make(Type::kDiscover);
  d = encode_vec(p);
  d[16] = 0x42;  // not a category
  fix_crc(d);
  EXPECT_EQ(decode_vec(d), DecodeError::kBadField);

  p = make(Type::kStartNormal);
  p.payload.start.imu_batch = 200;
  d = encode_vec(p);
  EXPECT_EQ(decode_vec(d), DecodeError::kBadField);
}

TEST_F(WireMalformed, EveryReasonIsCountedAndNamed) {
  DecodeStats s;
  for (size_t i = 1; i < static_cast<size_t>(DecodeError::kCount); ++i) {
    s.count(static_cast<DecodeError>(i));
    EXPECT_STRNE(to_string(static_cast<DecodeError>(i)), "invalid decode error");
  }
  EXPECT_EQ(s.total_dropped(), static_cast<uint32_t>(DecodeError::kCount) - 1);
  EXPECT_EQ(s.ok, 0u);
}

TEST(WireRandom, RandomBytesNeverDecodeAndNeverCrash) {
  std::mt19937 rng(1234);
  DecodeStats stats;
  Packet q;
  for (int i = 0; i < 20000; ++i) {
    std::vector<uint8_t> d(rng() % 1100);
    for (auto& b : d) b = static_cast<uint8_t>(rng());
    if (d.size() >= 2 && i % 2) {  // half of them get past the magic
      d[0] = kMagic0;
      d[1] = kMagic1;
    }
    stats.count(decode(d.data(), d.size(), &q));
  }
  EXPECT_EQ(stats.ok, 0u);  // a random 32-bit CRC match is a 1-in-4-billion event
  EXPECT_EQ(stats.total_dropped(), 20000u);
}

}  // namespace
}  // namespace cubexr::wire
