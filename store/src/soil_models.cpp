#include "furrow/store/soil_models.hpp"

#include "furrow/common/error.hpp"
#include "furrow/common/utc_time.hpp"

namespace furrow::store {
namespace {

constexpr const char* kColumns =
    "id, name, base_preset, preset_hash, preset_path, preset_json, depth_setpoint_mm, speed_setpoint_mps, target_n, "
    "run_ids_json, strength_pa, converged, calibration_json, created_at";

SoilModel read_model(sql::Statement& st) {
  SoilModel m;
  m.id = st.column_int(0);
  m.name = st.column_text(1);
  m.base_preset = st.column_text(2);
  m.preset_hash = st.column_text(3);
  m.preset_path = st.column_text(4);
  m.preset = nlohmann::json::parse(st.column_text(5));
  m.depth_setpoint_mm = st.column_double(6);
  m.speed_setpoint_mps = st.column_double(7);
  m.target_n = st.column_double(8);
  m.run_ids = nlohmann::json::parse(st.column_text(9)).get<std::vector<std::int64_t>>();
  m.strength_pa = st.column_double(10);
  m.converged = st.column_int(11) != 0;
  m.calibration = nlohmann::json::parse(st.column_text(12));
  m.created_at = st.column_text(13);
  return m;
}

std::vector<SoilModel> query(sql::Database& db, const std::string& where, const std::string& arg = "") {
  auto st = db.prepare(std::string("SELECT ") + kColumns + " FROM soil_models " + where);
  if (!arg.empty()) st.bind(1, std::string_view(arg));
  std::vector<SoilModel> out;
  while (st.step()) out.push_back(read_model(st));
  return out;
}

}  // namespace

nlohmann::json SoilModel::to_json() const {
  return {{"id", id},
          {"name", name},
          {"base_preset", base_preset},
          {"preset_hash", preset_hash},
          {"preset_path", preset_path},
          {"depth_setpoint_mm", depth_setpoint_mm},
          {"speed_setpoint_mps", speed_setpoint_mps},
          {"target_n", target_n},
          {"run_ids", run_ids},
          {"strength_pa", strength_pa},
          {"converged", converged},
          {"calibration", calibration},
          {"created_at", created_at},
          {"preset", preset}};
}

SoilModels::SoilModels(sql::Database& db) : db_(db) {
  if (db_.user_version() < 6) throw Error(db_.path() + ": the run store has no soil models (schema older than v6)");
}

std::int64_t SoilModels::add(const SoilModel& m) {
  sql::Transaction tx(db_);
  if (!query(db_, "WHERE name = ?1", m.name).empty())
    throw Error(db_.path() + ": a soil model named '" + m.name + "' is already stored");
  auto ins = db_.prepare(
      "INSERT INTO soil_models (name, base_preset, preset_hash, preset_path, preset_json, depth_setpoint_mm, "
      "speed_setpoint_mps, target_n, run_ids_json, strength_pa, converged, calibration_json, created_at) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)");
  ins.bind(1, std::string_view(m.name)).bind(2, std::string_view(m.base_preset)).bind(3, std::string_view(m.preset_hash))
      .bind(4, std::string_view(m.preset_path)).bind(5, std::string_view(m.preset.dump())).bind(6, m.depth_setpoint_mm)
      .bind(7, m.speed_setpoint_mps).bind(8, m.target_n).bind(9, std::string_view(nlohmann::json(m.run_ids).dump()))
      .bind(10, m.strength_pa).bind(11, m.converged ? 1 : 0).bind(12, std::string_view(m.calibration.dump()))
      .bind(13, std::string_view(m.created_at.empty() ? utc_now_iso8601() : m.created_at));
  ins.step();
  const std::int64_t id = db_.last_insert_rowid();
  tx.commit();
  return id;
}

std::vector<SoilModel> SoilModels::list() { return query(db_, "ORDER BY id"); }

std::optional<SoilModel> SoilModels::by_name(const std::string& name) {
  auto v = query(db_, "WHERE name = ?1", name);
  if (v.empty()) return std::nullopt;
  return v.front();
}

std::optional<SoilModel> SoilModels::newest_for(const std::string& base_preset) {
  auto v = query(db_, "WHERE base_preset = ?1 ORDER BY id DESC LIMIT 1", base_preset);
  if (v.empty()) return std::nullopt;
  return v.front();
}

}  // namespace furrow::store
