// DBC parser: every statement kind, multiplexing, float signals, and the
// errors (with line and column) for malformed or inconsistent files.
#include <gtest/gtest.h>

#include <filesystem>

#include "devices/dbc/dbc_parser.hpp"
#include "tests/source_root.hpp"

namespace demtrack::dbc {
namespace {

// The repository root, from this file's own (absolute) path.
const std::string kRoot = demtrack::test::source_root();

constexpr std::string_view kSample = R"(VERSION "1.2"

NS_ :
	NS_DESC_
	CM_
	BA_DEF_
	SG_MUL_VAL_

BS_:

BU_: Ecu Logger

VAL_TABLE_ Onoff 0 "off" 1 "on" ;

BO_ 100 Engine: 8 Ecu
 SG_ Speed : 0|16@1+ (0.125,0) [0|8000] "rpm" Logger
 SG_ Temp : 23|8@0- (1,-40) [-40|215] "degC" Logger,Ecu
 SG_ Mode M : 32|4@1+ (1,0) [0|15] "" Logger
 SG_ Load m1 : 40|8@1+ (0.5,0) [0|100] "%" Logger
 SG_ Torque m2 : 40|16@1- (0.1,0) [0|0] "Nm" Logger

BO_ 2147484672 Ext: 8 Ecu
 SG_ Value : 0|32@1- (1,0) [0|0] "" Logger
 SG_ Precise : 32|32@1- (1,0) [0|0] "" Logger

BO_ 300 Dbl: 8 Ecu
 SG_ D : 0|64@1- (1,0) [0|0] "m" Logger

BO_ 400 ExtMux: 4 Ecu
 SG_ Outer M : 0|8@1+ (1,0) [0|0] "" Logger
 SG_ Inner m1M : 8|8@1+ (1,0) [0|0] "" Logger
 SG_ Leaf m3 : 16|16@1+ (1,0) [0|0] "" Logger

BO_TX_BU_ 100 : Ecu,Logger;

CM_ "network comment";
CM_ BU_ Ecu "engine ECU";
CM_ BO_ 100 "engine data";
CM_ SG_ 100 Speed "crank \"speed\"";
BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;
BA_DEF_ SG_ "GenSigStartValue" FLOAT -1e6 1e6;
BA_DEF_ "BusType" STRING ;
BA_DEF_ BU_ "NodeKind" ENUM "Gateway","Sensor";
BA_DEF_DEF_ "GenMsgCycleTime" 100;
BA_DEF_DEF_ "BusType" "CAN";
BA_ "BusType" "CAN FD";
BA_ "GenMsgCycleTime" BO_ 100 20;
BA_ "GenSigStartValue" SG_ 100 Temp 2.5e1;
BA_ "NodeKind" BU_ Ecu 1;
VAL_ 100 Mode 1 "load" 2 "torque" ;
SIG_VALTYPE_ 2147484672 Precise : 1;
SIG_VALTYPE_ 300 D : 2;
SG_MUL_VAL_ 400 Inner Outer 1-1;
SG_MUL_VAL_ 400 Leaf Inner 3-5, 7-7;
)";

TEST(DbcParser, ParsesEveryStatementKind) {
  const auto r = parse(kSample);
  ASSERT_TRUE(r.database) << r.error->to_string();
  const Database& db = *r.database;
  EXPECT_EQ(db.version, "1.2");
  EXPECT_EQ(db.nodes, (std::vector<std::string>{"Ecu", "Logger"}));
  EXPECT_EQ(db.value_tables.at("Onoff").at(1), "on");
  ASSERT_EQ(db.messages.size(), 4U);

  const Message* e = db.find("Engine");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->id, 100U);
  EXPECT_FALSE(e->extended);
  EXPECT_EQ(e->size, 8U);
  EXPECT_EQ(e->sender, "Ecu");
  EXPECT_EQ(e->comment, "engine data");
  EXPECT_EQ(std::get<std::int64_t>(e->attributes.at("GenMsgCycleTime")), 20);
  const Signal* speed = e->find_signal("Speed");
  ASSERT_NE(speed, nullptr);
  EXPECT_EQ(speed->order, ByteOrder::little_endian);
  EXPECT_FALSE(speed->is_signed);
  EXPECT_EQ(speed->factor, 0.125);
  EXPECT_EQ(speed->maximum, 8000);
  EXPECT_EQ(speed->unit, "rpm");
  EXPECT_EQ(speed->comment, "crank \"speed\"");
  const Signal* temp = e->find_signal("Temp");
  EXPECT_EQ(temp->order, ByteOrder::big_endian);
  EXPECT_TRUE(temp->is_signed);
  EXPECT_EQ(temp->offset, -40);
  EXPECT_EQ(temp->receivers, (std::vector<std::string>{"Logger", "Ecu"}));
  EXPECT_EQ(std::get<double>(temp->attributes.at("GenSigStartValue")), 25.0);
  const Signal* mode = e->find_signal("Mode");
  EXPECT_EQ(mode->mux_role, MuxRole::multiplexer);
  EXPECT_EQ(mode->value_descriptions.at(2), "torque");
  const Signal* load = e->find_signal("Load");
  EXPECT_EQ(load->mux_role, MuxRole::multiplexed);
  EXPECT_EQ(load->multiplexer, e->signal_index("Mode"));
  ASSERT_EQ(load->mux_ranges.size(), 1U);
  EXPECT_EQ(load->mux_ranges[0].low, 1U);

  const Message* ext = db.find(0x80000400U);
  ASSERT_NE(ext, nullptr);
  EXPECT_TRUE(ext->extended);
  EXPECT_EQ(ext->id, 0x400U);
  EXPECT_EQ(ext->find_signal("Precise")->value_type, ValueType::float32);
  EXPECT_EQ(db.find(0x400U), nullptr);  // standard 0x400 is another frame
  EXPECT_EQ(db.find("Dbl")->signals[0].value_type, ValueType::float64);

  const Message* xm = db.find("ExtMux");
  const Signal* inner = xm->find_signal("Inner");
  EXPECT_EQ(inner->mux_role, MuxRole::both);
  EXPECT_EQ(inner->multiplexer, xm->signal_index("Outer"));
  const Signal* leaf = xm->find_signal("Leaf");
  EXPECT_EQ(leaf->multiplexer, xm->signal_index("Inner"));
  ASSERT_EQ(leaf->mux_ranges.size(), 2U);
  EXPECT_EQ(leaf->mux_ranges[0].high, 5U);
  EXPECT_EQ(leaf->mux_ranges[1].low, 7U);

  EXPECT_EQ(db.comment, "network comment");
  EXPECT_EQ(db.node_comments.at("Ecu"), "engine ECU");
  EXPECT_EQ(std::get<std::string>(db.attributes.at("BusType")), "CAN FD");
  const AttributeDefinition* cycle = db.find_attribute("GenMsgCycleTime");
  ASSERT_NE(cycle, nullptr);
  EXPECT_EQ(cycle->object, AttributeObject::message);
  EXPECT_EQ(std::get<std::int64_t>(*cycle->default_value), 100);
  EXPECT_EQ(db.find_attribute("NodeKind")->enum_values.size(), 2U);
}

TEST(DbcParser, DropsVectorIndependentPseudoMessage) {
  const auto r = parse(
      "BO_ 3221225472 VECTOR__INDEPENDENT_SIG_MSG: 0 Vector__XXX\n"
      " SG_ Orphan : 0|8@1+ (1,0) [0|0] \"\" Vector__XXX\n"
      "BO_ 1 A: 1 X\n");
  ASSERT_TRUE(r.database) << r.error->to_string();
  ASSERT_EQ(r.database->messages.size(), 1U);
  EXPECT_EQ(r.database->messages[0].name, "A");
}

struct ErrorCase {
  const char* text;
  int line;
  int column;
  const char* message_part;
};

class DbcParserErrors : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(DbcParserErrors, NamesLineColumnAndCause) {
  const ErrorCase c = GetParam();
  const auto r = parse(c.text);
  ASSERT_FALSE(r.database);
  ASSERT_TRUE(r.error);
  EXPECT_EQ(r.error->line, c.line) << r.error->to_string();
  EXPECT_EQ(r.error->column, c.column) << r.error->to_string();
  EXPECT_NE(r.error->message.find(c.message_part), std::string::npos) << r.error->to_string();
}

INSTANTIATE_TEST_SUITE_P(
    All, DbcParserErrors,
    ::testing::Values(
        ErrorCase{"BO_ 1 A: 8 X\n SG_ S : 60|8@1+ (1,0) [0|0] \"\" X\n", 2, 10, "does not fit"},
        ErrorCase{"BO_ 1 A: 2 X\n SG_ S : 7|24@0+ (1,0) [0|0] \"\" X\n", 2, 10, "does not fit"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ S : 0|8@2+ (1,0) [0|0] \"\" X\n", 2, 14, "byte order"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ S : 0|8@1* (1,0) [0|0] \"\" X\n", 2, 15,
                  "unexpected character '*'"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (1;0) [0|0] \"\" X\n", 2, 19, "expected ','"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ S : 0|0@1+ (1,0) [0|0] \"\" X\n", 2, 12,
                  "length must be 1..64"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ S : 0|65@1+ (1,0) [0|0] \"\" X\n", 2, 12, "exceeds 64"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ S x3 : 0|8@1+ (1,0) [0|0] \"\" X\n", 2, 8,
                  "multiplexer indicator"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ S m3 : 0|8@1+ (1,0) [0|0] \"\" X\n", 2, 1, "no SG_MUL_VAL_"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\n SG_ S : 8|8@1+ (1,0) [0|0] "
                  "\"\" X\n",
                  3, 6, "duplicate signal"},
        ErrorCase{"BO_ 1 A: 8 X\nBO_ 1 B: 8 X\n", 2, 5, "duplicate message id"},
        ErrorCase{"BO_ 2048 A: 8 X\n", 1, 5, "exceeds 11 bits"},
        ErrorCase{"BO_ 1 A: 65 X\n", 1, 10, "exceeds 64"},
        ErrorCase{" SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\n", 1, 2, "outside a message"},
        ErrorCase{"FOO_ 1;\n", 1, 1, "unknown keyword 'FOO_'"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ S : 0|16@1+ (1,0) [0|0] \"\" X\nSIG_VALTYPE_ 1 S : 1;\n", 3,
                  20, "needs 32"},
        ErrorCase{"BA_ \"Nope\" 3;\n", 1, 5, "undefined attribute"},
        ErrorCase{"BA_DEF_ BO_ \"C\" INT 0 10;\nBO_ 1 A: 8 X\nBA_ \"C\" BO_ 1 11;\n", 3, 15,
                  "outside [0, 10]"},
        ErrorCase{"BA_DEF_ \"C\" BOOL;\n", 1, 13, "unknown attribute type 'BOOL'"},
        ErrorCase{"VERSION \"abc\n", 1, 9, "unterminated string"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ M1 M : 0|8@1+ (1,0) [0|0] \"\" X\n SG_ V : 8|8@1+ (1,0) "
                  "[0|0] \"\" X\n"
                  "SG_MUL_VAL_ 1 M1 V 1-1;\n",
                  4, 18, "is not a multiplexer"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ M1 M : 0|8@1+ (1,0) [0|0] \"\" X\n SG_ V m1 : 8|8@1+ (1,0) "
                  "[0|0] \"\" X\n"
                  "SG_MUL_VAL_ 1 V M1 5-2;\n",
                  4, 20, "below its start"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (0,0) [0|0] \"\" X\n", 2, 6, "factor 0"},
        ErrorCase{"BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\nCM_ SG_ 1 S \"c\"\n", 4, 1,
                  "expected ';'"}));

TEST(DbcParser, ParseFileNamesThePath) {
  const auto r = parse_file("/nonexistent/file.dbc");
  ASSERT_TRUE(r.error);
  EXPECT_EQ(r.error->to_string(), "/nonexistent/file.dbc:0:0: cannot open file");
}

TEST(DbcParser, ShippedMti680DbcParses) {
  const auto r = parse_file(kRoot + "/devices/dbc/xsens_mti680.dbc");
  ASSERT_TRUE(r.database) << r.error->to_string();
  EXPECT_NE(r.database->find(0x21), nullptr);
  EXPECT_NE(r.database->find("SampleTime"), nullptr);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front().to_string();
}

}  // namespace
}  // namespace demtrack::dbc
