// The strict TOML reader shared by device profiles, calibration files and
// demtrackd's configuration: each getter's value, and the exact message
// and position of each problem it reports.
#include "devices/toml/toml_checker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace demtrack {
namespace {

using Messages = std::vector<std::string>;

Messages messages(TomlChecker& c) {
  Messages out;
  for (const auto& e : c.take_sorted_errors()) out.push_back(e.to_string());
  return out;
}

// Parses `text` (which must be valid TOML) into `root`.
toml::table parsed(TomlChecker& c, std::string_view text) {
  auto root = c.parse(text);
  EXPECT_TRUE(root) << (c.errors().empty() ? "" : c.errors()[0].to_string());
  return root ? std::move(*root) : toml::table{};
}

TEST(TomlChecker, SyntaxErrorHasPositionAndNoKey) {
  TomlChecker c("s.toml");
  EXPECT_FALSE(c.parse("a = 1\nb = \n"));
  ASSERT_EQ(c.errors().size(), 1u);
  const TomlError& e = c.errors()[0];
  EXPECT_EQ(e.file, "s.toml");
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.key, "");
  EXPECT_EQ(e.message.rfind("TOML syntax: ", 0), 0u) << e.message;
  EXPECT_EQ(e.to_string().rfind("s.toml:2:", 0), 0u) << e.to_string();
  EXPECT_EQ(e.to_string().find("key '"), std::string::npos) << e.to_string();
}

TEST(TomlChecker, UnknownKeysListTheAllowedOnes) {
  TomlChecker c("u.toml");
  const auto root = parsed(c, "a = 1\n[t]\nx = 1\ncolour = 2\n");
  c.allow_keys(root, "", {"a", "t"});
  c.allow_keys(*root.get("t")->as_table(), "t", {"x", "y"});
  EXPECT_EQ(messages(c),
            (Messages{"u.toml:4:1: key 't.colour': unknown key; expected one of: x, y"}));
}

TEST(TomlChecker, StringsChoicesAndMissingKeys) {
  TomlChecker c("c.toml");
  const auto root = parsed(c, "[t]\nname = \"ok\"\nkind = \"robot\"\nnum = 3\nempty = \"\"\n");
  const toml::table& t = *root.get("t")->as_table();
  EXPECT_EQ(c.string(t, "t", "name", true), "ok");
  EXPECT_EQ(c.choice(t, "t", "name", true, {"ok", "fine"}), "ok");
  EXPECT_FALSE(c.string(t, "t", "absent", false));  // optional: no error
  EXPECT_FALSE(c.string(t, "t", "absent", true));
  EXPECT_FALSE(c.choice(t, "t", "kind", false, {"glove", "imu"}));
  EXPECT_FALSE(c.string(t, "t", "num", false));
  EXPECT_FALSE(c.non_empty_string(t, "t", "empty", false, "a device name"));
  EXPECT_EQ(c.non_empty_string(t, "t", "name", false, "a device name"), "ok");
  EXPECT_EQ(messages(c),
            (Messages{"c.toml:1:1: key 't.absent': missing; expected a string",
                      "c.toml:3:8: key 't.kind': 'robot' is not valid; expected one of: glove, imu",
                      "c.toml:4:7: key 't.num': expected a string, found an integer",
                      "c.toml:5:9: key 't.empty': expected a device name, found an empty string"}));
}

TEST(TomlChecker, IntegerRangesDecimalOrWithHex) {
  TomlChecker c("i.toml");
  const auto root = parsed(c, "port = 70000\nvid = 0x12345\nsensor = \"0\"\nok = 255\n");
  EXPECT_FALSE(c.integer(root, "", "port", false, 1, 65535));
  EXPECT_FALSE(c.integer(root, "", "vid", false, 0, 0xFFFF, RangeStyle::with_hex));
  EXPECT_FALSE(c.integer(root, "", "sensor", false, 0, 255));
  EXPECT_FALSE(c.integer(root, "", "id", true, 0, 0x7FF, RangeStyle::with_hex));
  EXPECT_EQ(c.integer(root, "", "ok", true, 0, 255), 255);
  EXPECT_EQ(messages(c),
            (Messages{"i.toml:1:1: key 'id': missing; expected an integer 0..2047 (0x7ff)",
                      "i.toml:1:8: key 'port': expected an integer 1..65535, found 70000",
                      "i.toml:2:7: key 'vid': expected an integer 0..65535 (0xffff), found 74565",
                      "i.toml:3:10: key 'sensor': expected an integer 0..255, found a string"}));
}

TEST(TomlChecker, NumbersAreFiniteAndInRange) {
  TomlChecker c("n.toml");
  const auto root =
      parsed(c, "a = nan\nb = -inf\nc = 2\nd = \"x\"\ne = 1001\nf = -nan\ng = 0.25\nh = true\n");
  EXPECT_FALSE(c.number(root, "", "a", true));
  EXPECT_FALSE(c.number(root, "", "b", true));
  EXPECT_EQ(c.number(root, "", "c", true), 2.0);  // an integer reads as a number
  EXPECT_FALSE(c.number(root, "", "d", true));
  EXPECT_FALSE(c.number(root, "", "e", true, 1, 1000));
  EXPECT_FALSE(c.number(root, "", "f", true, 0.5, 60));  // NaN's sign bit does not show
  EXPECT_EQ(c.number(root, "", "g", true, 0, 1), 0.25);
  EXPECT_FALSE(c.number(root, "", "h", false, 0, 1));
  EXPECT_FALSE(c.number(root, "", "z", true, 0.5, 60));
  EXPECT_EQ(messages(c),
            (Messages{"n.toml:1:1: key 'z': missing; expected a number 0.5..60",
                      "n.toml:1:5: key 'a': expected a finite number, found nan",
                      "n.toml:2:5: key 'b': expected a finite number, found -inf",
                      "n.toml:4:5: key 'd': expected a number, found a string",
                      "n.toml:5:5: key 'e': expected a number 1..1000, found 1001",
                      "n.toml:6:5: key 'f': expected a number 0.5..60, found nan",
                      "n.toml:8:5: key 'h': expected a number 0..1, found a boolean"}));
}

TEST(TomlChecker, BooleansRequiredOrNot) {
  TomlChecker c("b.toml");
  const auto root = parsed(c, "[t]\non = true\nnum = 1\n");
  const toml::table& t = *root.get("t")->as_table();
  EXPECT_EQ(c.boolean(t, "t", "on", true), true);
  EXPECT_FALSE(c.boolean(t, "t", "off", false));
  EXPECT_FALSE(c.boolean(t, "t", "off", true));
  EXPECT_FALSE(c.boolean(t, "t", "num", false));
  EXPECT_EQ(messages(c), (Messages{"b.toml:1:1: key 't.off': missing; expected true or false",
                                   "b.toml:3:7: key 't.num': expected true or false, found an "
                                   "integer"}));
}

TEST(TomlChecker, ArraysOfTablesKeepTheFilesIndices) {
  TomlChecker c("a.toml");
  const auto root = parsed(c, "[out]\nvmc = [3, {port = 1}]\ndds = 4\n");
  const toml::table& out = *root.get("out")->as_table();
  const auto vmc = c.tables(out, "out", "vmc");
  ASSERT_EQ(vmc.size(), 2u);
  EXPECT_EQ(vmc[0], nullptr);
  ASSERT_NE(vmc[1], nullptr);
  EXPECT_EQ(c.integer(*vmc[1], TomlChecker::indexed("out.vmc", 1), "port", true, 1, 9), 1);
  EXPECT_TRUE(c.tables(out, "out", "dds").empty());
  EXPECT_TRUE(c.tables(out, "out", "absent").empty());
  EXPECT_EQ(c.table(out, "out", "dds"), nullptr);
  EXPECT_EQ(messages(c),
            (Messages{"a.toml:2:8: key 'out.vmc[0]': expected a table, found an integer",
                      "a.toml:3:7: key 'out.dds': expected an array of tables ([[out.dds]]), "
                      "found an integer",
                      "a.toml:3:7: key 'out.dds': expected a table, found an integer"}));
}

TEST(TomlChecker, ArraysOfStringsAndOfChoices) {
  TomlChecker c("s.toml");
  const auto root =
      parsed(c, "dirs = [\"a\", \"b\"]\nbad = [\"a\", 2]\ngroup = [\"x\", \"q\"]\nflat = \"a\"\n");
  EXPECT_EQ(c.strings(root, "", "dirs", true), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(c.choices(root, "", "dirs", true, {"a", "b", "c"}),
            (std::vector<std::string>{"a", "b"}));
  EXPECT_FALSE(c.strings(root, "", "bad", false));
  EXPECT_FALSE(c.choices(root, "", "group", false, {"x", "y"}));
  EXPECT_FALSE(c.strings(root, "", "flat", false));
  EXPECT_FALSE(c.strings(root, "", "absent", false));
  EXPECT_EQ(messages(c),
            (Messages{"s.toml:2:13: key 'bad[1]': expected a string, found an integer",
                      "s.toml:3:15: key 'group[1]': 'q' is not valid; expected one of: x, y",
                      "s.toml:4:8: key 'flat': expected an array of strings, found a string"}));
}

TEST(TomlChecker, ElementValuesNameTheirFullPath) {
  TomlChecker c("e.toml");
  const auto root = parsed(c, "q = [1.0, inf, \"z\", 7]\n");
  const toml::array& q = *root.get("q")->as_array();
  EXPECT_EQ(c.number_value(*q.get(0), "q[0]"), 1.0);
  EXPECT_FALSE(c.number_value(*q.get(1), "q[1]"));
  EXPECT_FALSE(c.integer_value(*q.get(2), "q[2]", 0, 255));
  EXPECT_EQ(c.integer_value(*q.get(3), "q[3]", 0, 255), 7);
  EXPECT_FALSE(c.number_value(*q.get(3), "q[3]", 8, 9));
  EXPECT_EQ(messages(c), (Messages{"e.toml:1:11: key 'q[1]': expected a finite number, found inf",
                                   "e.toml:1:16: key 'q[2]': expected an integer 0..255, found a "
                                   "string",
                                   "e.toml:1:21: key 'q[3]': expected a number 8..9, found 7"}));
}

TEST(TomlChecker, ErrorsSortByPositionWholeFileFirstAndStably) {
  TomlChecker c("o.toml");
  const auto root = parsed(c, "a = 1\nb = 2\n");
  c.error(root.get("b")->source(), "b", "second line");
  c.error(root.get("a")->source(), "a", "first");
  c.error(root.get("a")->source(), "a", "first, again");
  c.file_error("x", "whole file");
  EXPECT_EQ(messages(c),
            (Messages{"o.toml:0:0: key 'x': whole file", "o.toml:1:5: key 'a': first",
                      "o.toml:1:5: key 'a': first, again", "o.toml:2:5: key 'b': second line"}));
  EXPECT_TRUE(c.errors().empty());
}

TEST(TomlChecker, PathsAndPositions) {
  EXPECT_EQ(TomlChecker::dotted("", "name"), "name");
  EXPECT_EQ(TomlChecker::dotted("output.vmc[0]", "port"), "output.vmc[0].port");
  EXPECT_EQ(TomlChecker::indexed("imu", 3), "imu[3]");
  TomlChecker c("p.toml");
  const auto root = parsed(c, "[t]\n\nk = 1\n");
  const toml::table& t = *root.get("t")->as_table();
  EXPECT_EQ(TomlChecker::where(t, "k").begin.line, 3u);
  EXPECT_EQ(TomlChecker::where(t, "absent").begin.line, 1u);
}

TEST(TomlChecker, UnreadableFile) {
  EXPECT_EQ(unreadable_file_error("/nonexistent/demtrack/x.toml", "cannot open file").to_string(),
            "/nonexistent/demtrack/x.toml:0:0: cannot open file");
}

}  // namespace
}  // namespace demtrack
