#pragma once
// Which columns of another logger's CSV hold the time and the three link forces, in which units,
// and how its text is written (docs/csv-import.md). The default is furrow's own CSV: t_s,
// top_link_n, left_pin_n, right_pin_n, in seconds and newtons.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/fieldlog/csv_text.hpp"

namespace furrow::fieldlog {

enum class Quantity { time, force };

// Seconds or newtons in one of `unit` ("kN": 1000), or nullopt for a unit furrow does not know.
std::optional<double> unit_factor(Quantity q, std::string_view unit);
// The units furrow knows, for messages: "s, ms, min" or "N, kN, daN, lbf, kgf".
std::string known_units(Quantity q);

struct CsvColumn {
  Quantity quantity = Quantity::force;
  // The header cell that is this column holds one of these names, alone or followed by its unit
  // in brackets ("Top link [kN]", "Top link (kN)"). The first names the column in messages.
  std::vector<std::string> names;
  std::string unit;  // as the mapping gives it; empty: as the file states it, else s or N
  double scale = 1;  // applied after the unit: -1 for a pin wired in compression

  // Whether header cell `cell` is this column; `unit_in_cell` gets the unit it states, if any.
  bool matches(std::string_view cell, std::string& unit_in_cell) const;
};

struct CsvMapping {
  CsvColumn time{Quantity::time, {"t_s", "time_s"}, "s"};
  CsvColumn top_link{Quantity::force, {"top_link_n", "force_top_n"}, "N"};
  CsvColumn left_pin{Quantity::force, {"left_pin_n", "force_left_n"}, "N"};
  CsvColumn right_pin{Quantity::force, {"right_pin_n", "force_right_n"}, "N"};
  char delimiter = 0;  // 0: told by the header line
  DecimalSeparator decimal = DecimalSeparator::automatic;
  TextEncoding encoding = TextEncoding::automatic;
  std::string where = kDefaultWhere;  // the mapping, as messages name it: its file

  static constexpr const char* kDefaultWhere = "furrow's default mapping";
  bool is_default() const { return where == kDefaultWhere; }

  // Errors are furrow::Error naming `where` and the key; unknown keys are errors.
  static CsvMapping from_json(const nlohmann::json& j, const std::string& where);
  static CsvMapping load(const std::filesystem::path& path);
};

}  // namespace furrow::fieldlog
