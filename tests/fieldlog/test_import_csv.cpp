// Other loggers' CSV exports (HBM catman, Dewesoft, an ANSI export) imported through a column
// mapping give the samples that the same drive gives as furrow's own CSV of newtons; and each
// way such a file can be wrong is named by file, line and column, with nothing stored.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>

#include "furrow/common/json_file.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/fieldlog/csv_mapping.hpp"
#include "furrow/fieldlog/csv_text.hpp"
#include "furrow/fieldlog/replay.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "support/doc_blocks.hpp"
#include "support/temp_dir.hpp"
#include "fieldlog/replay_helpers.hpp"

using namespace furrow;
using namespace furrow::fieldlog;
using furrow::testing::TempDir;

namespace {

ReplayOptions defaults() { return furrow::testing::replay_defaults(); }

CsvMapping mapping(const std::string& json_text) {
  return CsvMapping::from_json(parse_json_text(json_text, "map.json"), "map.json");
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// UTF-16LE bytes of `text`, which holds ASCII and (as u"" literals) anything else.
std::string utf16le(const std::u16string& text) {
  std::string out;
  for (const char16_t u : text) {
    out += static_cast<char>(u & 0xFF);
    out += static_cast<char>(u >> 8);
  }
  return out;
}
std::u16string widen(const std::string& ascii) { return std::u16string(ascii.begin(), ascii.end()); }

// `v` / 10^places written out exactly, with `sep` before the decimals.
std::string fixed(long long v, int places, char sep = '.') {
  std::string digits = std::to_string(v < 0 ? -v : v);
  while (static_cast<int>(digits.size()) <= places) digits.insert(digits.begin(), '0');
  std::string s = (v < 0 ? "-" : "") + digits.substr(0, digits.size() - static_cast<std::size_t>(places));
  if (places > 0) s += sep + digits.substr(digits.size() - static_cast<std::size_t>(places));
  return s;
}

// One drive at 100 Hz, forces in millinewtons so that N, daN and kN all write them exactly.
struct Row {
  long long t_ms, top_mn, left_mn, right_mn;
};
std::vector<Row> drive(int n) {
  std::vector<Row> rows;
  for (int i = 0; i < n; ++i)
    rows.push_back({10LL * i, -1500000 - 137LL * (i % 50), 3100000 + 1013LL * (i % 37), 2900000 - 911LL * (i % 23)});
  return rows;
}

std::string newton_csv(const std::vector<Row>& rows) {
  std::string s = "t_s,top_link_n,left_pin_n,right_pin_n\n";
  for (const auto& r : rows)
    s += fixed(r.t_ms, 3) + "," + fixed(r.top_mn, 3) + "," + fixed(r.left_mn, 3) + "," + fixed(r.right_mn, 3) + "\n";
  return s;
}

bool close(double a, double b, double rel = 1e-9) { return std::abs(a - b) <= rel * std::max({std::abs(a), std::abs(b), 1.0}); }

void expect_same_samples(store::RunStore& st, std::int64_t want_run, std::int64_t got_run) {
  const auto want = st.samples(want_run), got = st.samples(got_run);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    ASSERT_TRUE(close(got[i].t_s, want[i].t_s)) << i << ": " << got[i].t_s << " " << want[i].t_s;
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(close(got[i].force_n[k], want[i].force_n[k])) << i << " " << k;
    ASSERT_TRUE(close(got[i].draft_n, want[i].draft_n)) << i;
    ASSERT_TRUE(close(got[i].vertical_n, want[i].vertical_n)) << i;
  }
}

// The message of the furrow::Error that importing `bytes` as `name` throws; nothing may be stored.
std::string import_error(const TempDir& dir, const std::string& name, const std::string& bytes, const CsvMapping& m) {
  store::RunStore st(dir.file(name + ".db"));
  write_bytes(dir.file(name), bytes);
  std::string e;
  try {
    import_csv(st, dir.file(name), defaults(), m);
    ADD_FAILURE() << name << " was imported";
  } catch (const Error& err) {
    e = err.what();
  }
  EXPECT_TRUE(st.list_runs().empty()) << name << ": a failed import stored a run";
  return e;
}

const char* kCatmanMapping = R"({
  "time":      {"column": "Time  1 - default sample rate", "unit": "s"},
  "top_link":  {"column": "Top link", "unit": "kN"},
  "left_pin":  {"column": "Pin left"},
  "right_pin": {"column": "Pin right", "scale": -1},
  "delimiter": "auto", "decimal": "auto", "encoding": "auto"
})";

const std::u16string kCatmanHead =
    u"\"catman Export: drive 220 mm \U0001F69C\"\r\n"
    u"\"Sensor\";\"U9C top link; PW15 pins, 1 \u00B5V/V\"\r\n"
    u"\"Time  1 - default sample rate\";\"Top link\";\"Pin left\";\"Pin right\";\"Temperature\"\r\n"
    u"\"s\";\"kN\";\"kN\";\"kN\";\"\u00B0C\"\r\n";

}  // namespace

TEST(CsvText, CellsDelimitersAndNumbers) {
  EXPECT_EQ(detect_delimiter("a;b,c"), ';');
  EXPECT_EQ(detect_delimiter("a\tb,c"), '\t');
  EXPECT_EQ(detect_delimiter("\"a;b\",c"), ',');  // quoted: not a delimiter
  EXPECT_EQ(split_cells(R"( "Top ""link"" ; 2" ;x ; ""; 3,5)", ';'),
            (std::vector<std::string>{"Top \"link\" ; 2", "x", "", "3,5"}));
  std::string why;
  EXPECT_EQ(*parse_number("3,25", DecimalSeparator::point_or_comma, why), 3.25);
  EXPECT_EQ(*parse_number("-3.25e3", DecimalSeparator::point_or_comma, why), -3250);
  EXPECT_EQ(*parse_number("+1,5E-3", DecimalSeparator::comma, why), 0.0015);
  EXPECT_FALSE(parse_number("3,25", DecimalSeparator::point, why));
  EXPECT_FALSE(parse_number("3.25", DecimalSeparator::comma, why));
  EXPECT_FALSE(parse_number("1.234,5", DecimalSeparator::point_or_comma, why));
  EXPECT_NE(why.find("thousands separators"), std::string::npos) << why;
  for (const char* bad : {"", "+", "+-1", "0x10", "inf", "nan", "1e999", "1 000", "1,2,3", "12 kN"})
    EXPECT_FALSE(parse_number(bad, DecimalSeparator::point_or_comma, why)) << bad;
  EXPECT_EQ(resolve_decimal(DecimalSeparator::automatic, ','), DecimalSeparator::point);
  EXPECT_EQ(resolve_decimal(DecimalSeparator::automatic, ';'), DecimalSeparator::point_or_comma);
}

TEST(CsvText, EncodingsAreToldAndDecodedLineByLine) {
  const auto lines_of = [](const std::string& bytes, TextEncoding e = TextEncoding::automatic) {
    std::istringstream in(bytes);
    TextLines t(in, "x.csv", e);
    std::vector<std::string> out;
    std::string l;
    while (t.next(l)) out.push_back(l);
    return std::make_pair(t.encoding(), out);
  };
  const std::vector<std::string> want{"a;\xC2\xB5", "", "\xF0\x9F\x9A\x9C"};  // µ, an empty line, U+1F69C
  EXPECT_EQ(lines_of("\xEF\xBB\xBF" "a;\xC2\xB5\r\n\r\n\xF0\x9F\x9A\x9C"), std::make_pair(TextEncoding::utf8, want));
  EXPECT_EQ(lines_of("\xFF\xFE" + utf16le(u"a;\u00B5\r\n\r\n\U0001F69C")), std::make_pair(TextEncoding::utf16le, want));
  std::string be;  // big-endian, without a mark: told by its NUL bytes
  for (const char16_t u : std::u16string(u"a;\u00B5\n\n\U0001F69C")) be += static_cast<char>(u >> 8), be += static_cast<char>(u & 0xFF);
  EXPECT_EQ(lines_of(be), std::make_pair(TextEncoding::utf16be, want));
  EXPECT_EQ(lines_of(utf16le(u"a;\u00B5\n\n\U0001F69C")).first, TextEncoding::utf16le);
  EXPECT_EQ(lines_of("a;\xB5\n\n", TextEncoding::latin1).second, (std::vector<std::string>{"a;\xC2\xB5", ""}));
  EXPECT_EQ(lines_of("").second.size(), 0u);
  // Lines longer than a read, across the reads' boundaries, in UTF-16.
  std::u16string longer;
  for (int i = 0; i < 3000; ++i) longer += widen(std::to_string(i) + ";" + std::string(static_cast<std::size_t>(i % 97), 'x') + "\r\n");
  const auto many = lines_of("\xFF\xFE" + utf16le(longer)).second;
  ASSERT_EQ(many.size(), 3000u);
  EXPECT_EQ(many[2999], "2999;" + std::string(2999 % 97, 'x'));
  // A mark that is not the encoding stated.
  try {
    lines_of("\xFF\xFE" + utf16le(u"a"), TextEncoding::utf8);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.csv:1: starts with a utf-16le byte order mark, but the encoding given is utf-8"),
              std::string::npos) << e.what();
  }
}

TEST(CsvMapping, UnitsAndWhatTheParserRefuses) {
  EXPECT_EQ(*unit_factor(Quantity::force, "kN"), 1000);
  EXPECT_EQ(*unit_factor(Quantity::force, "daN"), 10);
  EXPECT_EQ(*unit_factor(Quantity::force, "lbf"), 4.4482216152605);
  EXPECT_EQ(*unit_factor(Quantity::force, "kgf"), 9.80665);
  EXPECT_EQ(*unit_factor(Quantity::time, "ms"), 1e-3);
  EXPECT_EQ(*unit_factor(Quantity::time, "min"), 60);
  EXPECT_FALSE(unit_factor(Quantity::time, "kN"));
  EXPECT_FALSE(unit_factor(Quantity::force, "kp"));
  std::string u;
  const CsvColumn top{Quantity::force, {"Top link"}, "", 1};
  EXPECT_TRUE(top.matches("Top link", u) && u.empty());
  EXPECT_TRUE(top.matches("Top link [kN]", u) && u == "kN");
  EXPECT_TRUE(top.matches("Top link(daN)", u) && u == "daN");
  EXPECT_FALSE(top.matches("Top link 2", u));
  const CsvColumn own_brackets{Quantity::force, {"Oberlenker (U1)"}, "", 1};
  EXPECT_TRUE(own_brackets.matches("Oberlenker (U1)", u) && u.empty());  // not a unit: part of the name

  const auto m = mapping(kCatmanMapping);
  EXPECT_EQ(m.time.names, std::vector<std::string>{"Time  1 - default sample rate"});
  EXPECT_EQ(m.top_link.unit, "kN");
  EXPECT_EQ(m.right_pin.scale, -1);
  EXPECT_EQ(m.delimiter, 0);
  const auto refused = [](const std::string& text) {
    try {
      mapping(text);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string cols = R"("time": {"column": "t"}, "top_link": {"column": "a"}, "left_pin": {"column": "b"}, )";
  EXPECT_EQ(refused("{" + cols + R"("right_pin": {"colum": "c"}})"),
            "map.json.right_pin: unknown key 'colum' (expected one of: column, unit, scale)");
  EXPECT_EQ(refused("{" + cols + R"("right_pin": {"column": "c"}, "delimeter": ";"})"),
            "map.json: unknown key 'delimeter' (expected one of: time, top_link, left_pin, right_pin, delimiter, decimal, encoding)");
  EXPECT_EQ(refused("{" + cols + R"("right_pin": {"column": "c", "unit": "kp"}})"),
            "map.json.right_pin: field 'unit': unknown unit 'kp' (known: N, kN, daN, lbf, kgf)");
  EXPECT_EQ(refused(R"({"time": {"column": "t", "scale": 2}})"), "map.json.time: unknown key 'scale' (expected one of: column, unit)");
  EXPECT_EQ(refused("{" + cols + R"("right_pin": {"column": "a"}})"),
            "map.json: field 'right_pin': names the column 'a' that top_link names");
  EXPECT_EQ(refused("{" + cols.substr(0, cols.size() - 2) + "}"), "map.json: field 'right_pin': missing");
  EXPECT_EQ(refused("{" + cols + R"("right_pin": {"column": "c", "scale": 0}})"), "map.json.right_pin: field 'scale': must not be zero");
  EXPECT_NE(refused("{" + cols + R"("right_pin": {"column": "c"}, "encoding": "cp1252"})").find("field 'encoding': 'cp1252'"),
            std::string::npos);
  TempDir dir;
  write_bytes(dir.file("m.json"), R"({"time": {"column": "t", "units": "s"}})");
  EXPECT_THROW(
      {
        try {
          CsvMapping::load(dir.file("m.json"));
        } catch (const Error& e) {
          EXPECT_EQ(std::string(e.what()), dir.file("m.json") + ".time: unknown key 'units' (expected one of: column, unit)");
          throw;
        }
      },
      Error);
}

TEST(ImportCsv, CatmanUtf16WithInfoLinesDecimalCommaAndAUnitsRowGivesTheNewtonSamples) {
  TempDir dir;
  const auto rows = drive(2000);  // about 150 kB of UTF-16: lines cross the reader's chunks
  std::u16string text = kCatmanHead;
  for (const auto& r : rows)
    text += widen(fixed(12500 + r.t_ms, 3, ',') + ";" + fixed(r.top_mn, 6, ',') + ";" + fixed(r.left_mn, 6, ',') + ";" +
                  fixed(-r.right_mn, 6, ',') + ";21,4\r\n");  // the right pin wired in compression
  write_bytes(dir.file("drive.csv"), "\xFF\xFE" + utf16le(text));
  write_bytes(dir.file("plain.csv"), newton_csv(rows));
  store::RunStore st(dir.file("r.db"));
  const auto plain = import_csv(st, dir.file("plain.csv"), defaults());
  const auto catman = import_csv(st, dir.file("drive.csv"), defaults(), mapping(kCatmanMapping));
  EXPECT_EQ(catman.summary.sample_count, 2000);
  expect_same_samples(st, plain.run_id, catman.run_id);
  EXPECT_EQ(st.get_run(catman.run_id)->info.source, "csv:" + dir.file("drive.csv"));
}

TEST(ImportCsv, DewesoftUtf8BomCrlfUnitsInBracketsAndEmptyTrailingRows) {
  TempDir dir;
  const auto rows = drive(300);
  std::string text = "\xEF\xBB\xBF" "Time [ms];Top [kN];Left (daN);Right [N]\r\n";
  for (const auto& r : rows)
    text += fixed(r.t_ms, 0) + ";" + fixed(r.top_mn, 6) + ";" + fixed(r.left_mn, 4) + ";" + fixed(r.right_mn, 3) + "\r\n";
  text += ";;;\r\n;;;\r\n\r\n";
  write_bytes(dir.file("dewe.csv"), text);
  write_bytes(dir.file("plain.csv"), newton_csv(rows));
  store::RunStore st(dir.file("r.db"));
  const auto plain = import_csv(st, dir.file("plain.csv"), defaults());
  const auto dewe = import_csv(st, dir.file("dewe.csv"), defaults(), mapping(R"({
    "time": {"column": "Time"}, "top_link": {"column": "Top"}, "left_pin": {"column": "Left"},
    "right_pin": {"column": "Right", "unit": "N"}})"));
  expect_same_samples(st, plain.run_id, dewe.run_id);
}

TEST(ImportCsv, Latin1ExportWithMicroInItsInfoLinesAndUnitsFromTheMapping) {
  TempDir dir;
  const auto rows = drive(200);
  // Windows-1252 / Latin-1 bytes: 0xB5 is µ, 0xB0 is °, 0xDC is Ü.
  std::string text = "Messung\t120 \xB5" "m/m, DMS-Br\xFC" "cke 2 mV/V\nTemperatur 21 \xB0" "C\n"
                     "Zeit\tOberlenker (\xDC" "1)\tUnterlenker links\tUnterlenker rechts\n";
  char buf[64];
  const auto lbf = [&](long long mn) {
    std::snprintf(buf, sizeof buf, "%.17g", static_cast<double>(mn) / 1000 / 4.4482216152605);
    std::string s = buf;
    for (auto& c : s)
      if (c == '.') c = ',';
    return s;
  };
  for (const auto& r : rows)
    text += fixed(r.t_ms, 3, ',') + "\t" + lbf(r.top_mn) + "\t" + lbf(r.left_mn) + "\t" + lbf(r.right_mn) + "\n";
  write_bytes(dir.file("ansi.csv"), text);
  write_bytes(dir.file("plain.csv"), newton_csv(rows));
  const std::string map = R"json({
    "time": {"column": "Zeit", "unit": "s"}, "top_link": {"column": "Oberlenker (Ü1)", "unit": "lbf"},
    "left_pin": {"column": "Unterlenker links", "unit": "lbf"}, "right_pin": {"column": "Unterlenker rechts", "unit": "lbf"},
    "delimiter": "tab", "decimal": ",", "encoding": "latin-1"})json";
  store::RunStore st(dir.file("r.db"));
  const auto plain = import_csv(st, dir.file("plain.csv"), defaults());
  const auto ansi = import_csv(st, dir.file("ansi.csv"), defaults(), mapping(map));
  expect_same_samples(st, plain.run_id, ansi.run_id);
  // Read as UTF-8 (the default), the µ is named, and the way out with it.
  auto m = mapping(map);
  m.encoding = TextEncoding::automatic;
  const auto e = import_error(dir, "ansi-auto.csv", text, m);
  EXPECT_NE(e.find("ansi-auto.csv:1: not valid UTF-8 (byte 0xB5 at offset 12); an ANSI export? Give \"encoding\": \"latin-1\""),
            std::string::npos) << e;
}

TEST(ImportCsv, EachWayAnExportCanBeWrongIsNamedByFileLineAndColumn) {
  TempDir dir;
  const auto catman = mapping(kCatmanMapping);
  const std::string head = "\"Time  1 - default sample rate\";\"Top link\";\"Pin left\";\"Pin right\"\n";
  const std::string rows = "0,00;1;2;3\n0,01;1;2;3\n";
  auto e = import_error(dir, "missing.csv", "\"catman\"\n\"Time  1 - default sample rate\";\"Top link\";\"Pin left\";\"Pin rigth\"\n" + rows, catman);
  EXPECT_EQ(e, dir.file("missing.csv") + ": no header line: no line names all of 'Time  1 - default sample rate', 'Top link', "
                                         "'Pin left', 'Pin right' (the columns of map.json); the closest, line 2, has no 'Pin right'");
  e = import_error(dir, "nothing.csv", "a;b\n1;2\n", catman);
  EXPECT_NE(e.find("nothing.csv: no header line: no line names all of"), std::string::npos) << e;
  EXPECT_EQ(e.find("closest"), std::string::npos) << e;
  e = import_error(dir, "default.csv", "time,a,b,c\n0,1,2,3\n", CsvMapping{});
  EXPECT_NE(e.find("no line names all of 't_s', 'top_link_n', 'left_pin_n', 'right_pin_n' (the columns of furrow's default "
                   "mapping; --mapping names another logger's)"), std::string::npos) << e;

  auto says_newtons = catman;
  says_newtons.top_link.unit = "N";
  e = import_error(dir, "conflict.csv", head + "s;kN;kN;kN\n" + rows, says_newtons);
  EXPECT_NE(e.find("conflict.csv:2: column 2 (Top link): the file says 'kN', map.json says 'N'"), std::string::npos) << e;
  e = import_error(dir, "conflict2.csv", "Time  1 - default sample rate;Top link [daN];Pin left;Pin right\n" + rows, catman);
  EXPECT_NE(e.find("conflict2.csv:1: column 2 (Top link): the file says 'daN', map.json says 'kN'"), std::string::npos) << e;
  e = import_error(dir, "unit.csv", head + "s;kN;[kp];kN\n" + rows, catman);
  EXPECT_NE(e.find("unit.csv:2: column 3 (Pin left): unknown unit 'kp' (force units furrow knows: N, kN, daN, lbf, kgf)"),
            std::string::npos) << e;
  e = import_error(dir, "thousands.csv", head + "s;kN;kN;kN\n" + rows + "0,02;1;1.234,5;3\n", catman);
  EXPECT_NE(e.find("thousands.csv:5: column 3 (Pin left): '1.234,5' is not a number: it has both '.' and ','"),
            std::string::npos) << e;
  e = import_error(dir, "range.csv", head + "s;kN;kN;kN\n" + rows + "0,02;1e306;2;3\n", catman);
  EXPECT_NE(e.find("range.csv:5: column 2 (Top link): '1e306' is out of range"), std::string::npos) << e;
  e = import_error(dir, "partial.csv", head + rows + "0,02;1;2;\n", catman);
  EXPECT_NE(e.find("partial.csv:4: column 4 (Pin right): empty, where the row's other columns are not"), std::string::npos) << e;
  e = import_error(dir, "short.csv", head + rows + "0,02;1\n", catman);
  EXPECT_NE(e.find("short.csv:4: column 3 (Pin left) missing"), std::string::npos) << e;
  e = import_error(dir, "time.csv", head + rows + "0,01;1;2;3\n", catman);
  EXPECT_NE(e.find("time.csv:4: column 1 (Time  1 - default sample rate): time does not increase"), std::string::npos) << e;

  std::u16string lone = widen(head + rows) + u"0,02;1;2;3 ";
  lone += static_cast<char16_t>(0xD83D);  // the first half of an emoji, alone
  lone += u"\n";
  e = import_error(dir, "surrogate.csv", "\xFF\xFE" + utf16le(lone), catman);
  EXPECT_NE(e.find("surrogate.csv:4: not valid UTF-16 (a lone surrogate 0xD83D at character 12)"), std::string::npos) << e;
  const std::string odd = utf16le(widen(head + rows + "0,02;1;2;3"));  // no mark: told by its NULs
  e = import_error(dir, "odd.csv", odd.substr(0, odd.size() - 1), catman);
  EXPECT_NE(e.find("odd.csv:4: the file ends in half a UTF-16 character (an odd number of bytes)"), std::string::npos) << e;
}

TEST(ImportCsv, TheDocumentedMappingAndExampleImport) {
  const auto m = CsvMapping::from_json(parse_json_text(furrow::testing::doc_block("docs/csv-import.md", "csv-mapping"), "doc"), "doc");
  EXPECT_EQ(m.top_link.names, std::vector<std::string>{"Top link"});
  EXPECT_EQ(m.right_pin.scale, -1);
  TempDir dir;
  write_bytes(dir.file("catman.csv"), furrow::testing::doc_block("docs/csv-import.md", "csv-catman-example"));
  write_bytes(dir.file("newtons.csv"), furrow::testing::doc_block("docs/csv-import.md", "csv-newtons-example"));
  store::RunStore st(dir.file("r.db"));
  const auto plain = import_csv(st, dir.file("newtons.csv"), defaults());
  const auto catman = import_csv(st, dir.file("catman.csv"), defaults(), m);
  EXPECT_GE(catman.summary.sample_count, 3);
  expect_same_samples(st, plain.run_id, catman.run_id);
  EXPECT_NEAR(st.samples(catman.run_id)[0].draft_n, 4294.32, 0.01);  // docs/hitch.md's worked example
}

// A cell's bytes are quoted in the message as text: a NUL no longer ends the message before its
// reason, and no control byte reaches the terminal.
TEST(ImportCsv, ControlBytesInQuotedCellsAreWrittenOutAndTheWholeMessageSurvives) {
  TempDir dir;
  const std::string head = "t_s,top_link_n,left_pin_n,right_pin_n\n0,1,2,3\n";
  auto e = import_error(dir, "nul.csv", head + std::string("0.01,1\0x,2,3\n", 13), CsvMapping{});
  EXPECT_EQ(e.find('\0'), std::string::npos);
  EXPECT_NE(e.find("nul.csv:3: column 2 (top_link_n): '1\\0x' is not a number"), std::string::npos) << e;
  e = import_error(dir, "ctl.csv", "t_s,top_link_n [k\x01N],left_pin_n,right_pin_n\n0,1,2,3\n", CsvMapping{});
  EXPECT_NE(e.find("ctl.csv:1: column 2 (top_link_n): unknown unit 'k\\x01N' (force units"), std::string::npos) << e;
  // U+009B, the C1 control that a terminal may read as CSI.
  e = import_error(dir, "c1.csv", head + "0.01,2,\xC2\x9B" "5;1m,3\n", CsvMapping{});
  EXPECT_NE(e.find("c1.csv:3: column 3 (left_pin_n): '\\u009b5;1m' is not a number"), std::string::npos) << e;
  for (const char c : e) EXPECT_FALSE(static_cast<unsigned char>(c) < 0x20) << "a raw control byte in: " << e;
}

// Forces that are each finite can give a draft that is not; such a run was stored complete with
// a draft of inf, and its simulation queued.
TEST(ImportCsv, LinkForcesWhoseDraftOverflowsAreAnErrorNamingTheLineAndNothingIsStored) {
  // The signs that add up in the draft with the built-in hitch geometry.
  const auto links = defaults().geometry.links_at(defaults().info.depth_setpoint_mm);
  std::string forces;
  for (int signs = 0; signs < 8 && forces.empty(); ++signs) {
    const auto f = [&](int k) { return (signs >> k & 1) ? -1.7e308 : 1.7e308; };
    if (!std::isfinite(links.implement_force(f(0), f(1), f(2)).x))
      for (int k = 0; k < 3; ++k) forces += std::string(k ? ", " : "") + (f(k) < 0 ? "-" : "") + "1.7e308";
  }
  ASSERT_FALSE(forces.empty()) << "no link forces of 1.7e308 N overflow the draft";
  std::string row = forces;
  row.erase(std::remove(row.begin(), row.end(), ' '), row.end());
  TempDir dir;
  const std::string head = "t_s,top_link_n,left_pin_n,right_pin_n\n0,1,2,3\n";
  auto e = import_error(dir, "inf.csv", head + "0.01," + row + "\n0.02,1,2,3\n", CsvMapping{});
  EXPECT_NE(e.find("inf.csv:3: the draft from this row's link forces (" + forces + ") is out of range"), std::string::npos) << e;
  // Each draft finite, their squares not: the run's statistics are refused too.
  std::string rows = head;
  for (int i = 1; i < 40; ++i) rows += std::to_string(i) + (i % 2 ? ",-1e200,1e200,1e200\n" : ",1e200,-1e200,-1e200\n");
  e = import_error(dir, "big.csv", rows, CsvMapping{});
  EXPECT_NE(e.find("big.csv: the run's draft standard deviation is out of range"), std::string::npos) << e;
  // Nothing is queued either: the run was never stored.
  store::RunStore st(dir.file("inf.csv.db"));
  jobs::JobQueue q(st.db());
  EXPECT_TRUE(q.list().empty());
}

TEST(ImportCsv, AHeaderNamingAMappedColumnTwiceIsAnErrorNamingBothColumns) {
  TempDir dir;
  auto e = import_error(dir, "dup.csv", "t_s,top_link_n,left_pin_n,top_link_n,right_pin_n\n0,1,2,3,4\n", CsvMapping{});
  EXPECT_NE(e.find("dup.csv:1: the header names 'top_link_n' twice, in columns 2 ('top_link_n') and 4 ('top_link_n')"),
            std::string::npos) << e;
  e = import_error(dir, "dup-unit.csv", "# export\nt_s,top_link_n,left_pin_n,right_pin_n,t_s [ms]\n0,1,2,3,4\n", CsvMapping{});
  EXPECT_NE(e.find("dup-unit.csv:2: the header names 't_s' twice, in columns 1 ('t_s') and 5 ('t_s [ms]')"), std::string::npos) << e;
  // A name that only holds another's as its bracketed base is not the same column.
  const auto m = mapping(R"j({"time": {"column": "t"}, "top_link": {"column": "Force (top)"}, "left_pin": {"column": "Force"},
                              "right_pin": {"column": "R"}})j");
  store::RunStore st(dir.file("ok.db"));
  write_bytes(dir.file("ok.csv"), "t,Force (top),Force,R\n0,1,2,3\n0.01,1,2,3\n");
  EXPECT_EQ(import_csv(st, dir.file("ok.csv"), defaults(), m).summary.sample_count, 2);
}

// Issue 40: the commonest mistake, a decimal comma with ',' between cells, is named as such
// (it was "time does not increase", or worse, numbers cut in two read without a word).
TEST(ImportCsv, ADecimalCommaWithACommaDelimiterIsNamed) {
  TempDir dir;
  auto e = import_error(dir, "comma.csv", "t_s,top_link_n,left_pin_n,right_pin_n\n0,00,-1500,5,3100,0,2900,0\n0,01,-1510,5,3120,0,2890,0\n",
                        CsvMapping{});
  EXPECT_NE(e.find("comma.csv:2: rows have more cells than the header (8, the header 4): a decimal comma with ',' as "
                   "delimiter?"),
            std::string::npos)
      << e;
  // Empty cells after the last column (a trailing delimiter) are no such clash.
  store::RunStore st(dir.file("ok.db"));
  write_bytes(dir.file("trailing.csv"), "t_s,top_link_n,left_pin_n,right_pin_n\n0,1,2,3,\n0.01,1,2,3,,\n");
  EXPECT_EQ(import_csv(st, dir.file("trailing.csv"), defaults()).summary.sample_count, 2);
}

namespace {

// A catman-like export: an optional "Recorded" line, an optional absolute-time column.
std::string timed_csv(const std::string& recorded, const std::string& abs_first) {
  std::string s = "\"catman Export\"\n";
  if (!recorded.empty()) s += "\"Recorded\";\"" + recorded + "\"\n";
  s += std::string("t_s;top_link_n;left_pin_n;right_pin_n") + (abs_first.empty() ? "" : ";Abs. time") + "\n";
  for (int i = 0; i < 5; ++i)
    s += "0," + std::to_string(i) + ";-1500;3100;2900" + (abs_first.empty() ? "" : ";" + (i == 0 ? abs_first : "x")) + "\n";
  return s;
}

ReplayResult import_text(store::RunStore& st, const TempDir& dir, const std::string& name, const std::string& text,
                         const std::string& given = "") {
  write_bytes(dir.file(name), text);
  auto o = defaults();
  o.info.started_at = given;
  return import_csv(st, dir.file(name), std::move(o));
}

}  // namespace

// Issue 40: an import's started_at is the file's (its absolute-time column's first row, else
// the "Recorded" line), an explicit one wins, and the result says where it came from.
TEST(ImportCsv, StartTimeFromTheAbsoluteTimeColumnElseTheRecordedLineAndAGivenOneWins) {
  TempDir dir;
  store::RunStore st(dir.file("t.db"));
  auto r = import_text(st, dir, "rec.csv", timed_csv("2026-04-14T10:31:02+02:00", ""));
  EXPECT_EQ(st.get_run(r.run_id)->started_at, "2026-04-14T08:31:02.000Z");
  EXPECT_EQ(r.started_at, "2026-04-14T08:31:02.000Z");
  EXPECT_EQ(r.started_from, "line 2 ('Recorded')");
  r = import_text(st, dir, "abs.csv", timed_csv("2026-04-14T10:31:02+02:00", "2026-04-14 08:31:05.250125Z"));
  EXPECT_EQ(st.get_run(r.run_id)->started_at, "2026-04-14T08:31:05.250125Z");
  EXPECT_EQ(r.started_from, "column 5 ('Abs. time') of line 4");
  r = import_text(st, dir, "given.csv", timed_csv("2026-04-14T10:31:02+02:00", "2026-04-14 08:31:05Z"), "2026-05-01T00:00:00.000Z");
  EXPECT_EQ(st.get_run(r.run_id)->started_at, "2026-05-01T00:00:00.000Z");
  EXPECT_EQ(r.started_from, "--started-at");
  // A time with no zone is the local time of the importing computer, and the result says so.
  const char* tz = std::getenv("TZ");
  const std::string old_tz = tz ? tz : "";
  setenv("TZ", "CET-1CEST,M3.5.0,M10.5.0/3", 1);
  r = import_text(st, dir, "local.csv", timed_csv("14.04.2026 10:31:02", ""));
  if (tz) setenv("TZ", old_tz.c_str(), 1);
  else unsetenv("TZ");
  tzset();
  EXPECT_EQ(r.started_at, "2026-04-14T08:31:02.000Z");  // CEST, two hours ahead
  EXPECT_NE(r.started_from.find("names no zone: read as local time (TZ CET-1CEST"), std::string::npos) << r.started_from;
  // A "Recorded" line that holds no time: the import's time, and a warning.
  r = import_text(st, dir, "bad.csv", timed_csv("yesterday", ""));
  EXPECT_NE(r.warning.find("bad.csv:2: 'Recorded' says 'yesterday', not a date and time furrow reads"), std::string::npos)
      << r.warning;
  EXPECT_EQ(r.started_from, "the time of the import (no --started-at, and the file states no start)");
}

TEST(UtcTime, DateTimesWithOffsetsAndWithoutAreRead) {
  EXPECT_EQ(parse_date_time_us("2026-12-21T15:20:07Z", false), 1'797'866'407'000'000);
  EXPECT_EQ(parse_date_time_us("2026-12-21T16:20:07.123456+01:00", false), 1'797'866'407'123'456);
  EXPECT_EQ(parse_date_time_us("2026-12-21 14:50:07,5-0030", false), 1'797'866'407'500'000);
  EXPECT_EQ(parse_date_time_us("21.12.2026 15:20:07+00", false), 1'797'866'407'000'000);
  bool zoned = true;
  EXPECT_FALSE(parse_date_time_us("2026-12-21T15:20:07", false, &zoned)) << "no zone and none allowed";
  for (const char* bad : {"", "2026-12-21", "2026-13-01T00:00:00Z", "2026-12-21T15:20:07Q", "2026-12-21T15:20Z",
                          "2026-12-21T15:20:07+2"})
    EXPECT_FALSE(parse_date_time_us(bad, true)) << bad;
  EXPECT_EQ(utc_iso8601_us(1'797'866'407'000'042), "2026-12-21T15:20:07.000042Z");
}
