// Numbers as text (models/number_text.hpp): each formatter's contract on the values its
// header names, degenerate ones included. Exact strings: printf's formats are defined.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <linework/models/number_text.hpp>

namespace lm = linework::models;

TEST(NumberText, ExactTextRoundTrips) {
  for (const double v : {0.1, 1.0 / 3.0, -2.5e-300, 6.02214076e23}) {
    EXPECT_EQ(std::stod(lm::exactText(v)), v) << lm::exactText(v);
  }
  EXPECT_EQ(lm::exactText(std::numeric_limits<double>::infinity()), "inf");
}

TEST(NumberText, FixedTextHasNoNegativeZero) {
  EXPECT_EQ(lm::fixedText(1.23456), "1.235");
  EXPECT_EQ(lm::fixedText(-0.0001), "0.000");
  EXPECT_EQ(lm::fixedText(-0.5, 1), "-0.5");
  EXPECT_EQ(lm::fixedText(std::nan("")), "nan");
  EXPECT_EQ(lm::fixedText(-std::numeric_limits<double>::infinity()), "nan");
}

TEST(NumberText, SignificantTextKeepsTheDigitsAsked) {
  EXPECT_EQ(lm::significantText(0.880612), "0.8806");
  EXPECT_EQ(lm::significantText(12345.6), "1.235e+04");
  EXPECT_EQ(lm::significantText(2.0), "2");
  EXPECT_EQ(lm::significantText(3.14159, 2), "3.1");
  EXPECT_EQ(lm::significantText(std::nan("")), "nan");
}

TEST(NumberText, NumberOrNaNTakesWholeNumbersOnly) {
  EXPECT_EQ(lm::numberOrNaN("2.5"), 2.5);
  EXPECT_EQ(lm::numberOrNaN("-1e3"), -1000.0);
  EXPECT_TRUE(std::isnan(lm::numberOrNaN("")));
  EXPECT_TRUE(std::isnan(lm::numberOrNaN("2.5 mm")));
  EXPECT_TRUE(std::isnan(lm::numberOrNaN("abc")));
}
