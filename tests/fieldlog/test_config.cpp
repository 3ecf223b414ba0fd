#include <gtest/gtest.h>

#include "config_files.hpp"
#include "furrow/common/error.hpp"
#include "furrow/outputs/influx_sink.hpp"
#include "furrow/outputs/mqtt_sink.hpp"
#include "furrow/outputs/registry.hpp"
#include "support/doc_blocks.hpp"

using furrow::app::ServeConfig;
using furrow::web::is_loopback_address;
using nlohmann::json;

namespace {
furrow::outputs::MqttSinkConfig mqtt_of(const ServeConfig& c) {
  return furrow::outputs::MqttSinkConfig::from_json(furrow::JsonObject(c.outputs.at("mqtt"), "mqtt"));
}
furrow::outputs::InfluxSinkConfig influxdb_of(const ServeConfig& c) {
  return furrow::outputs::InfluxSinkConfig::from_json(furrow::JsonObject(c.outputs.at("influxdb"), "influxdb"));
}
}  // namespace

TEST(ServeConfig, DocumentedExampleLoads) {
  const auto c = ServeConfig::from_json(json::parse(furrow::testing::doc_block("docs/config.md", "config-example")), "doc");
  EXPECT_EQ(c.source, "serial:///dev/ttyUSB0?baud=115200");
  EXPECT_EQ(c.http.port, 8080);
  EXPECT_EQ(c.commit_interval_ms, 500);
  EXPECT_EQ(c.reconnect.max.count(), 5000);
  EXPECT_EQ(c.calibration, "/etc/furrow/calibration-2026-04.json");
  EXPECT_TRUE(c.soil_calibration.automatic());
  EXPECT_EQ(c.soil_calibration.calibrate_at_depth_mm, 220);
  EXPECT_EQ(c.soil_calibration.sim_replicas, 2);
  EXPECT_EQ(c.soil_calibration.soil_test_spheres, 3000);
  EXPECT_TRUE(c.outputs.count("mqtt"));
  EXPECT_EQ(mqtt_of(c).port, 1883);
  EXPECT_EQ(mqtt_of(c).queue_limit, 1000u);
  EXPECT_FALSE(ServeConfig{}.outputs.count("mqtt"));
  EXPECT_TRUE(c.outputs.count("influxdb"));
  EXPECT_EQ(influxdb_of(c).bucket, "field-2026");
  EXPECT_EQ(influxdb_of(c).token_file, "/etc/furrow/influxdb.token");
  EXPECT_FALSE(ServeConfig{}.outputs.count("influxdb"));
  // The token file is read when the daemon starts: a missing one is named.
  try {
    (void)furrow::outputs::make_output("influxdb", c.outputs.at("influxdb"));
    ADD_FAILURE() << "no token file, and no error";
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/etc/furrow/influxdb.token"), std::string::npos) << e.what();
  }
  for (const char* bad : {R"({"influxdb": {"api": "v2"}})", R"({"influxdb": {"url": "https://h:8086", "org": "o", "bucket": "b"}})",
                          R"({"influxdb": {"url": "http://h:8086", "org": "o"}})", R"({"influxdb": {"url": "http://h:8086", "api": "v1"}})",
                          R"({"influxdb": {"url": "http://h", "org": "o", "bucket": "b"}})",
                          R"({"influxdb": {"url": "http://h:8086", "org": "o", "bucket": "b", "token": "t"}})"}) {
    try {
      ServeConfig::from_json(json::parse(bad), "c.json");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const furrow::Error& e) {
      EXPECT_NE(std::string(e.what()).find("c.json"), std::string::npos) << e.what();
    }
  }
  for (const char* bad : {R"({"mqtt": {"port": 1883}})", R"({"mqtt": {"host": "h", "topic": "a/#"}})",
                          R"({"mqtt": {"host": "h", "queue_limit": 0}})", R"({"mqtt": {"host": "h", "qos": 2}})"}) {
    try {
      ServeConfig::from_json(json::parse(bad), "c.json");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const furrow::Error& e) {
      EXPECT_NE(std::string(e.what()).find("c.json"), std::string::npos) << e.what();
    }
  }
}

TEST(ServeConfig, SoilCalibrationIsAutoByDefaultAndItsKeysAreChecked) {
  EXPECT_TRUE(ServeConfig{}.soil_calibration.automatic());
  const auto off = ServeConfig::from_json(json::parse(R"({"soil_calibration": {"mode": "off"}})"), "s");
  EXPECT_FALSE(off.soil_calibration.automatic());
  EXPECT_EQ(off.to_json()["soil_calibration"]["mode"], "off");
  // The soil law: cohesive by default, cemented by name, anything else an error naming the key.
  EXPECT_EQ(ServeConfig{}.soil_calibration.soil_law, "cohesive");
  const auto cem = ServeConfig::from_json(json::parse(R"({"soil_calibration": {"soil_law": "cemented"}})"), "s");
  EXPECT_EQ(cem.soil_calibration.soil_law, "cemented");
  EXPECT_EQ(cem.to_json()["soil_calibration"]["soil_law"], "cemented");
  try {
    ServeConfig::from_json(json::parse(R"({"soil_calibration": {"soil_law": "bonded"}})"), "serve.json");
    ADD_FAILURE() << "accepted soil_law bonded";
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("soil_law"), std::string::npos) << e.what();
  }
  for (const char* bad : {R"({"soil_calibration": {"mode": "manual"}})", R"({"soil_calibration": {"replicas": 0}})",
                          R"({"soil_calibration": {"calibrate_at_depth_mm": -1}})", R"({"soil_calibration": {"depth": 220}})",
                          R"({"soil_calibration": {"soil_test_spheres": 10}})"}) {
    try {
      ServeConfig::from_json(json::parse(bad), "serve.json");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const furrow::Error& e) {
      EXPECT_NE(std::string(e.what()).find("serve.json"), std::string::npos) << e.what();
    }
  }
}

TEST(ServeConfig, UnknownKeyIsNamed) {
  try {
    ServeConfig::from_json(json::parse(R"({"sorce": "udp://127.0.0.1:5000"})"), "serve.json");
    FAIL();
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("serve.json: unknown key 'sorce'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"http": {"adress": "127.0.0.1"}})"), "s"), furrow::Error);
}

TEST(ServeConfig, NonLoopbackNeedsAToken) {
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"http": {"address": "0.0.0.0"}})"), "s"), furrow::Error);
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"http": {"address": "0.0.0.0", "token": "short"}})"), "s"), furrow::Error);
  const auto c = ServeConfig::from_json(json::parse(R"({"http": {"address": "0.0.0.0", "token": "0123456789abcdef0123"}})"), "s");
  EXPECT_EQ(*c.http.token, "0123456789abcdef0123");
  EXPECT_TRUE(is_loopback_address("127.0.0.1"));
  EXPECT_TRUE(is_loopback_address("::1"));
  EXPECT_FALSE(is_loopback_address("192.168.1.5"));
}

TEST(ServeConfig, RangesChecked) {
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"commit_interval_ms": 5000})"), "s"), furrow::Error);
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"http": {"port": 70000}})"), "s"), furrow::Error);
}

TEST(ServeConfig, WorkerSettings) {
  const ServeConfig d;
  EXPECT_TRUE(d.run_worker);
  EXPECT_EQ(d.result_dir, "results");
  EXPECT_EQ(d.bed_cache_dir, "");
  const auto c = ServeConfig::from_json(json::parse(furrow::testing::doc_block("docs/config.md", "config-example")), "doc");
  EXPECT_EQ(c.result_dir, "/var/lib/furrow/results");
  EXPECT_TRUE(c.run_worker);
  const auto off = ServeConfig::from_json(
      json::parse(R"({"run_worker": false, "worker_threads": 2, "worker_stale_after_s": 4, "bed_cache_dir": "/tmp/b"})"), "s");
  EXPECT_FALSE(off.run_worker);
  EXPECT_EQ(off.worker_threads, 2);
  EXPECT_EQ(off.worker_stale_after_s, 4);
  EXPECT_EQ(off.bed_cache_dir, "/tmp/b");
  EXPECT_EQ(off.to_json()["worker_stale_after_s"], 4);
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"worker_stale_after_s": 0})"), "s"), furrow::Error);
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"worker_threads": -1})"), "s"), furrow::Error);
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"checkpoint_every_s": 0})"), "s"), furrow::Error);
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"result_dir": ""})"), "s"), furrow::Error);
}
