// What the parser tolerates because cantools and the Vector tools accept
// it, each with a counted, specific warning. The inputs follow real vehicle
// DBC files of commaai/opendbc (MIT): the PSA AEE2010 files and Ford's
// CADS radar file carry the VECTOR__INDEPENDENT_SIG_MSG placeholder (the
// latter as id 1073741824, without the extended flag), the generated
// files comment and describe values of signals that are not (or no longer)
// defined, and node lists of Vector's CANdb++ wrap onto indented lines.
// Every case was a parse error before.
#include <gtest/gtest.h>

#include <string>

#include "devices/dbc/dbc_parser.hpp"

namespace demtrack::dbc {
namespace {

constexpr const char* kHeader = "VERSION \"\"\n\nNS_ :\n\tNS_DESC_\n\tCM_\n\tVAL_\n\nBS_:\n\n";

TEST(DbcTolerance, NodeListContinuedOnIndentedLines) {
  const std::string text = std::string(kHeader) +
                           "BU_: UTIL__Traminator CMM___Motor_SG\n"
                           "   CDS___Fahrdynamikregelung BVA___Automatikgetriebe\n"
                           "   ABS___Antiblockiersystem\n"
                           "\n"
                           "BO_ 968 Dyn_STT_CMM: 2 CMM___Motor_SG\n"
                           " SG_ P412_Com_stDeadPnt : 2|2@1+ (1,0) [0|3] \"\" Vector__XXX\n";
  const auto r = parse(text);
  ASSERT_TRUE(r.database) << r.error->to_string();
  EXPECT_EQ(
      r.database->nodes,
      (std::vector<std::string>{"UTIL__Traminator", "CMM___Motor_SG", "CDS___Fahrdynamikregelung",
                                "BVA___Automatikgetriebe", "ABS___Antiblockiersystem"}));
  ASSERT_NE(r.database->find("Dyn_STT_CMM"), nullptr);
  EXPECT_TRUE(r.warnings.empty());  // a valid layout, not a tolerance
}

TEST(DbcTolerance, IndependentSignalsPlaceholderWithoutExtendedFlag) {
  // Ford CADS radar: "BO_ 1073741824 VECTOR__INDEPENDENT_SIG_MSG: 0 Vector__XXX"
  // with signals stacked at bit 0 and a comment on one of them.
  const std::string text = std::string(kHeader) +
                           "BU_: MRR\n"
                           "BO_ 1073741824 VECTOR__INDEPENDENT_SIG_MSG: 0 Vector__XXX\n"
                           "   SG_ CAN_SENSOR_FOV_VER : 0|8@0+ (1,0) [0|255] \"deg\" Vector__XXX\n"
                           "   SG_ CAN_COUNTER : 0|4@0+ (1,0) [0|15] \"\" Vector__XXX\n"
                           "\n"
                           "BO_ 34 Active_Fault_Latched_2: 8 MRR\n"
                           "   SG_ IPMA_PCAN_MissingMsg : 3|1@1+ (1,0) [0|1] \"\" External_Tool\n"
                           "CM_ SG_ 3221225472 CAN_COUNTER \"placeholder signal\";\n";
  const auto r = parse(text);
  ASSERT_TRUE(r.database) << r.error->to_string();
  ASSERT_EQ(r.database->messages.size(), 1U);  // the placeholder is no frame
  EXPECT_EQ(r.database->messages[0].id, 34U);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings[0].to_string();
}

TEST(DbcTolerance, CommentsAndValuesOfUndefinedSignalsAreWarnedAndDropped) {
  const std::string text = std::string(kHeader) +
                           "BU_: XXX\n"
                           "BO_ 513 R_0x201: 8 XXX\n"
                           " SG_ CHECKSUM : 0|16@1+ (1,0) [0|65535] \"\" XXX\n"
                           "CM_ SG_ 513 COUNTER \"gone\";\n"
                           "CM_ BO_ 768 \"message gone\";\n"
                           "VAL_ 513 STATE 0 \"off\" 1 \"on\" ;\n"
                           "VAL_ 514 CHECKSUM 0 \"x\" ;\n"
                           "VAL_ 513 CHECKSUM 0 \"zero\" ;\n";
  const auto r = parse(text);
  ASSERT_TRUE(r.database) << r.error->to_string();
  ASSERT_EQ(r.warnings.size(), 4U);
  EXPECT_EQ(r.warning_count(WarningKind::unknown_reference), 4U);
  EXPECT_EQ(r.warnings[0].line, 13);
  EXPECT_EQ(r.warnings[0].column, 13);
  EXPECT_NE(r.warnings[0].message.find("CM_ SG_ names signal 'COUNTER', which message 'R_0x201' "
                                       "does not have; statement ignored"),
            std::string::npos)
      << r.warnings[0].to_string();
  EXPECT_NE(r.warnings[1].message.find("CM_ BO_ names message id 768"), std::string::npos);
  EXPECT_NE(r.warnings[2].message.find("VAL_ names signal 'STATE'"), std::string::npos);
  EXPECT_NE(r.warnings[3].message.find("VAL_ names message id 514"), std::string::npos);
  // The statements that name real signals still apply.
  const Signal* s = r.database->find(513)->find_signal("CHECKSUM");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->value_descriptions.at(0), "zero");
}

TEST(DbcTolerance, OtherReferencesToNothingAreWarnedToo) {
  const auto r = parse(
      "BA_DEF_ SG_ \"GenSigStartValue\" INT 0 100;\n"
      "BO_ 1 A: 8 X\n"
      " SG_ M1 M : 0|8@1+ (1,0) [0|0] \"\" X\n"
      " SG_ V m1 : 8|8@1+ (1,0) [0|0] \"\" X\n"
      "BA_ \"GenSigStartValue\" SG_ 1 Nope 3;\n"
      "SIG_VALTYPE_ 2 F : 1;\n"
      "SG_MUL_VAL_ 1 V Nope 1-1;\n");
  ASSERT_TRUE(r.database) << r.error->to_string();
  EXPECT_EQ(r.warning_count(WarningKind::unknown_reference), 3U);
  EXPECT_EQ(r.database->find(1)->find_signal("V")->mux_ranges.size(), 1U);  // m1 kept
}

TEST(DbcTolerance, FinalValueListWithoutSemicolon) {
  const std::string text = std::string(kHeader) +
                           "BU_: XXX\n"
                           "BO_ 1161 Dat_V2_BV: 8 XXX\n"
                           " SG_ P029_Com_stPrg : 11|2@0+ (1,0) [0|0] \"\" XXX\n"
                           "VAL_ 1161 P029_Com_stPrg 0 \"Normal\" 1 \"Sport\" 2 \"Neige\"";
  const auto r = parse(text);
  ASSERT_TRUE(r.database) << r.error->to_string();
  ASSERT_EQ(r.warnings.size(), 1U);
  EXPECT_EQ(r.warnings[0].kind, WarningKind::missing_semicolon);
  EXPECT_EQ(r.database->find(1161)->find_signal("P029_Com_stPrg")->value_descriptions.size(), 3U);
  // Inside the file a missing ';' is still an error (the next statement
  // would be read as values).
  const auto mid = parse(text + "\nVAL_ 1161 P029_Com_stPrg 0 \"x\";\n");
  ASSERT_FALSE(mid.database);
  EXPECT_NE(mid.error->message.find("expected value"), std::string::npos) << mid.error->to_string();
}

TEST(DbcTolerance, OverlappingSignalsAreWarned) {
  // Intel and Motorola signals sharing bits (cantools strict: "The signals
  // B and A are overlapping in message M."), and two that share only with
  // a signal of another multiplexer value (no overlap).
  const auto r = parse(
      "BO_ 1 M: 8 X\n"
      " SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\n"
      " SG_ B : 7|4@0+ (1,0) [0|0] \"\" X\n"
      " SG_ C : 16|8@1+ (1,0) [0|0] \"\" X\n"
      "BO_ 2 N: 8 X\n"
      " SG_ Mux M : 0|8@1+ (1,0) [0|0] \"\" X\n"
      " SG_ P m0 : 8|16@1+ (1,0) [0|0] \"\" X\n"
      " SG_ Q m1 : 8|8@1+ (1,0) [0|0] \"\" X\n"
      " SG_ R m1 : 23|4@0+ (1,0) [0|0] \"\" X\n"
      " SG_ S : 20|4@1+ (1,0) [0|0] \"\" X\n");
  ASSERT_TRUE(r.database) << r.error->to_string();
  ASSERT_EQ(r.warning_count(WarningKind::overlapping_signals), 2U);
  EXPECT_EQ(r.warnings[0].line, 3);
  EXPECT_NE(r.warnings[0].message.find("signals 'B' and 'A' of message 'M' share bits"),
            std::string::npos)
      << r.warnings[0].to_string();
  // S (bits 20..23) overlaps R (Motorola 23 down to 20), both present for Mux = 1.
  EXPECT_EQ(r.warnings[1].line, 10);
  EXPECT_NE(r.warnings[1].message.find("'S' and 'P'"), std::string::npos)
      << r.warnings[1].to_string();
}

TEST(DbcTolerance, AdjacentSignalsHaveNoWarning) {
  const auto r = parse(
      "BO_ 1 M: 8 X\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\n SG_ B : 15|8@0+ (1,0) [0|0] \"\" X\n");
  ASSERT_TRUE(r.database) << r.error->to_string();
  EXPECT_TRUE(r.warnings.empty());
}

}  // namespace
}  // namespace demtrack::dbc
