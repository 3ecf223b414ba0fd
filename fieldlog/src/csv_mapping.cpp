#include "furrow/fieldlog/csv_mapping.hpp"

#include <cmath>

#include "furrow/common/json_file.hpp"
#include "furrow/common/text.hpp"

namespace furrow::fieldlog {
namespace {

struct Unit {
  const char* name;
  double factor;
};
constexpr Unit kTimeUnits[] = {{"s", 1}, {"ms", 1e-3}, {"min", 60}};
// lbf and kgf exactly as defined (NIST SP 811): 0.45359237 kg at standard gravity 9.80665 m/s².
constexpr Unit kForceUnits[] = {{"N", 1}, {"kN", 1e3}, {"daN", 10}, {"lbf", 4.4482216152605}, {"kgf", 9.80665}};

template <std::size_t N>
std::optional<double> find_unit(const Unit (&units)[N], std::string_view name) {
  for (const auto& u : units)
    if (name == u.name) return u.factor;
  return std::nullopt;
}

}  // namespace

std::optional<double> unit_factor(Quantity q, std::string_view unit) {
  return q == Quantity::time ? find_unit(kTimeUnits, unit) : find_unit(kForceUnits, unit);
}

std::string known_units(Quantity q) {
  std::string s;
  const auto add = [&](const auto& units) {
    for (const auto& u : units) s += (s.empty() ? "" : ", ") + std::string(u.name);
  };
  if (q == Quantity::time) add(kTimeUnits);
  else add(kForceUnits);
  return s;
}

bool CsvColumn::matches(std::string_view cell, std::string& unit_in_cell) const {
  // "Name [unit]" or "Name (unit)": the unit is the last bracket, at the cell's end.
  std::string base, inner;
  bool bracketed = false;
  if (!cell.empty() && (cell.back() == ']' || cell.back() == ')')) {
    const auto open = cell.rfind(cell.back() == ']' ? '[' : '(');
    if (open != std::string_view::npos && open > 0) {
      base = trim_blanks(cell.substr(0, open));
      inner = trim_blanks(cell.substr(open + 1, cell.size() - open - 2));
      bracketed = true;
    }
  }
  for (const auto& n : names) {
    if (cell == n) {
      // A name that has brackets of its own ("Force (left)") states a unit only if it is one.
      unit_in_cell = bracketed && unit_factor(quantity, inner) ? inner : "";
      return true;
    }
    if (bracketed && base == n) {
      unit_in_cell = inner;
      return true;
    }
  }
  return false;
}

CsvMapping CsvMapping::from_json(const nlohmann::json& j, const std::string& where) {
  const JsonObject o(j, where);
  o.only({"time", "top_link", "left_pin", "right_pin", "delimiter", "decimal", "encoding"});
  CsvMapping m;
  m.where = where;
  const auto column = [&](const char* key, Quantity q) {
    const JsonObject c = o.object(key);
    if (q == Quantity::time) c.only({"column", "unit"});
    else c.only({"column", "unit", "scale"});
    CsvColumn col;
    col.quantity = q;
    col.names = {trim_blanks(c.string("column"))};  // header cells are trimmed too
    if (col.names[0].empty()) c.fail("column", "must name a header cell");
    col.unit = c.string_or("unit", "");
    if (!col.unit.empty() && !unit_factor(q, col.unit))
      c.fail("unit", "unknown unit '" + printable_text(col.unit) + "' (known: " + known_units(q) + ")");
    if (q == Quantity::force) {
      col.scale = c.number_or("scale", 1.0);
      if (col.scale == 0) c.fail("scale", "must not be zero");
    }
    return col;
  };
  m.time = column("time", Quantity::time);
  m.top_link = column("top_link", Quantity::force);
  m.left_pin = column("left_pin", Quantity::force);
  m.right_pin = column("right_pin", Quantity::force);
  const std::pair<const char*, const CsvColumn*> cols[] = {
      {"time", &m.time}, {"top_link", &m.top_link}, {"left_pin", &m.left_pin}, {"right_pin", &m.right_pin}};
  for (std::size_t a = 0; a < 4; ++a)
    for (std::size_t b = a + 1; b < 4; ++b)
      if (cols[a].second->names[0] == cols[b].second->names[0])
        o.fail(cols[b].first, "names the column '" + printable_text(cols[b].second->names[0]) + "' that " + cols[a].first + " names");

  const auto delimiter = o.string_or("delimiter", "auto");
  if (delimiter == "auto") m.delimiter = 0;
  else if (delimiter == ";" || delimiter == ",") m.delimiter = delimiter[0];
  else if (delimiter == "tab" || delimiter == "\t") m.delimiter = '\t';
  else o.fail("delimiter", "'" + printable_text(delimiter) + "' is not one of \"auto\", \";\", \",\", \"tab\"");
  const auto decimal = o.string_or("decimal", "auto");
  if (decimal == "auto") m.decimal = DecimalSeparator::automatic;
  else if (decimal == ".") m.decimal = DecimalSeparator::point;
  else if (decimal == ",") m.decimal = DecimalSeparator::comma;
  else o.fail("decimal", "'" + printable_text(decimal) + "' is not one of \"auto\", \".\", \",\"");
  const auto encoding = o.string_or("encoding", "auto");
  if (const auto e = encoding_named(encoding)) m.encoding = *e;
  else o.fail("encoding", "'" + printable_text(encoding) + "' is not one of \"auto\", \"utf-8\", \"utf-16le\", \"utf-16be\", \"latin-1\"");
  return m;
}

CsvMapping CsvMapping::load(const std::filesystem::path& path) {
  return from_json(read_json_file(path), path.string());
}

}  // namespace furrow::fieldlog
