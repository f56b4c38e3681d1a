// fms::Result, the one result type of the libraries' faces (runtime/result/result.h).
#include "result/result.h"

#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace fms {
namespace {

Result<int> half(int n) {
  if (n % 2 != 0) return fail("odd: " + std::to_string(n), Location{"numbers.txt", 3, 7});
  return n / 2;
}

Result<> even(int n) {
  if (n % 2 != 0) return fail("odd");
  return {};
}

TEST(Result, AValueOrAnErrorAndNeverBoth) {
  const Result<int> good = half(8);
  ASSERT_TRUE(good);
  EXPECT_TRUE(good.has_value());
  EXPECT_EQ(*good, 4);
  EXPECT_EQ(good.value_or(-1), 4);
  EXPECT_THROW((void)good.error(), BadResultAccess);

  const Result<int> bad = half(7);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message, "odd: 7");
  EXPECT_EQ(bad.error().kind, ErrorKind::kRejected);
  EXPECT_EQ(bad.value_or(-1), -1);
  // Reading the value of a failure is a programming error: an exception that says what failed.
  try {
    (void)bad.value();
    ADD_FAILURE() << "value() of a failure returned";
  } catch (const BadResultAccess& e) {
    EXPECT_STREQ(e.what(), "the value of a failed result was read (numbers.txt:3:7: odd: 7)");
  }

  EXPECT_TRUE(even(2));
  EXPECT_NO_THROW(even(2).value());
  ASSERT_FALSE(even(3));
  EXPECT_EQ(even(3).error().text(), "odd");
  EXPECT_THROW(even(3).value(), BadResultAccess);
  EXPECT_THROW((void)even(2).error(), BadResultAccess);
}

TEST(Result, AnErrorSaysWhereAsTheCompilerDoes) {
  EXPECT_EQ((Error{"m", Location{"f.vcl", 3, 7}}).text(), "f.vcl:3:7: m");
  EXPECT_EQ((Error{"m", Location{"f.vcl", 3, 0}}).text(), "f.vcl:3: m");
  EXPECT_EQ((Error{"m", Location{"f.vclb"}}).text(), "f.vclb: m");
  EXPECT_EQ((Error{"m", Location{}}).text(), "m");
  EXPECT_EQ(Error{"m"}.text(), "m");
  const Error io = fail("cannot open file", Location{"x"}, ErrorKind::kIo).error;
  EXPECT_TRUE(io.io());
  EXPECT_EQ(io.text(), "x: cannot open file");
}

TEST(Result, HoldsAndMovesValuesThatAreNotCopyable) {
  Result<std::vector<std::string>> r = std::vector<std::string>{"a", "b"};
  r->push_back("c");
  const std::vector<std::string> moved = std::move(r).value();
  EXPECT_EQ(moved.size(), 3u);
  Result<std::unique_ptr<int>> p = std::make_unique<int>(5);
  ASSERT_TRUE(p);
  EXPECT_EQ(**p, 5);
}

}  // namespace
}  // namespace fms
