#include "pldm/common/config.h"
#include "test_util.h"

#include <gtest/gtest.h>

namespace pldm
{
namespace
{
std::string errorOf(const std::function<void()>& f)
{
  return test::errorOf<ConfigError>(f);
}
}  // namespace

TEST(Config, ReadsTypedValuesAndDefaults)
{
  auto c = ConfigNode::loadString("a: 3\nb: 2.5\nc: true\nd: hi\ne: {f: 3.0e6}\n", "t.yaml");
  EXPECT_EQ(c.getInt("a", 0), 3);
  EXPECT_DOUBLE_EQ(c.getDouble("b", 0), 2.5);
  EXPECT_TRUE(c.getBool("c", false));
  EXPECT_EQ(c.getString("d", ""), "hi");
  EXPECT_EQ(c.child("e").getInt("f", 0), 3000000);
  EXPECT_EQ(c.getInt("missing", 7), 7);
  EXPECT_NO_THROW(c.checkNoUnknownKeys());
}

TEST(Config, UnknownKeysAreNamed)
{
  auto c = ConfigNode::loadString("a: 1\ntypo_key: 2\ne: {f: 1, g: 2}\n", "t.yaml");
  c.getInt("a", 0);
  c.child("e").getInt("f", 0);
  const std::string msg = errorOf([&] { c.checkNoUnknownKeys(); });
  EXPECT_NE(msg.find("typo_key"), std::string::npos) << msg;
  EXPECT_NE(msg.find("e.g"), std::string::npos) << msg;
  EXPECT_NE(msg.find("t.yaml"), std::string::npos) << msg;
}

TEST(Config, OutOfRangeAndWrongTypesNameTheKey)
{
  auto c = ConfigNode::loadString("x: {kappa: -1, n: 2.5, s: [1, 2], b: maybe, e: foo}\n", "k.yaml");
  auto x = c.child("x");
  std::string msg = errorOf([&] { x.getDouble("kappa", 1, 0.0, 10.0); });
  EXPECT_NE(msg.find("x.kappa"), std::string::npos) << msg;
  EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;
  msg = errorOf([&] { x.getInt("n", 1); });
  EXPECT_NE(msg.find("x.n must be an integer"), std::string::npos) << msg;
  msg = errorOf([&] { x.getDouble("s", 1); });
  EXPECT_NE(msg.find("x.s must be a number"), std::string::npos) << msg;
  msg = errorOf([&] { x.getBool("b", true); });
  EXPECT_NE(msg.find("x.b must be true or false"), std::string::npos) << msg;
  msg = errorOf([&] { x.getEnum("e", "a", {"a", "b"}); });
  EXPECT_NE(msg.find("not one of: a, b"), std::string::npos) << msg;
}

// A YAML complex key (`? [a, b]`) is no key a getter reads: checkNoUnknownKeys reports it as unknown (a ConfigError
// naming the file), it does not fail to convert it to a string (YAML::TypedBadConversion, before the fix).
TEST(Config, ComplexKeyIsReportedAsUnknownNotAConversionError)
{
  auto c = ConfigNode::loadString("a: 1\n? [p, q]\n: x\n", "complex.yaml");
  c.getInt("a", 0);
  EXPECT_THROW(c.checkNoUnknownKeys(), ConfigError);
  const std::string msg = errorOf([&] { c.checkNoUnknownKeys(); });
  EXPECT_NE(msg.find("complex.yaml: unknown config key(s): [p, q]"), std::string::npos) << msg;
}

TEST(Config, OptionalNullAndSyntaxErrors)
{
  auto c = ConfigNode::loadString("r: null\nq: 0.25\n", "o.yaml");
  EXPECT_FALSE(c.getOptionalDouble("r", 0, 1).has_value());
  EXPECT_DOUBLE_EQ(*c.getOptionalDouble("q", 0, 1), 0.25);
  EXPECT_FALSE(c.getOptionalDouble("absent", 0, 1).has_value());
  EXPECT_NE(errorOf([] { ConfigNode::loadString("a: [1, 2\n", "bad.yaml"); }).find("bad.yaml: YAML syntax error"),
            std::string::npos);
  EXPECT_NE(errorOf([] { ConfigNode::loadString("- 1\n- 2\n", "list.yaml"); }).find("must be a mapping"),
            std::string::npos);
  EXPECT_NE(errorOf([] { ConfigNode::loadFile("/nonexistent/x.yaml"); }).find("cannot open"), std::string::npos);
}

}  // namespace pldm
