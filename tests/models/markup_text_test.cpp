// Text inside XML and HTML (models/markup_text.hpp): the five characters that end text or
// a quoted attribute are replaced by their entities, everything else is kept byte for byte.
#include <gtest/gtest.h>

#include <linework/models/markup_text.hpp>

namespace lm = linework::models;

TEST(MarkupText, EscapesTheFiveCharactersAndKeepsTheRest) {
  EXPECT_EQ(lm::escapeMarkup("a<b & 'c' \"d\">"), "a&lt;b &amp; &#39;c&#39; &quot;d&quot;&gt;");
  EXPECT_EQ(lm::escapeMarkup("µm, 3°"), "µm, 3°");  // UTF-8 kept
  EXPECT_EQ(lm::escapeMarkup(""), "");
  EXPECT_EQ(lm::escapeMarkup("&amp;"), "&amp;amp;");  // escaped once more, never interpreted
}
