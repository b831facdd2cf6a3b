// Text inside XML and HTML: the one escaping of Linework's writers of markup (the MuJoCo
// MJCF model, the report.html pages).
#pragma once

#include <string>
#include <string_view>

namespace linework::models {

/// `text` with & < > " ' replaced by &amp; &lt; &gt; &quot; &#39;: safe in element text
/// and in single- or double-quoted attribute values of XML 1.0 and HTML. Other bytes,
/// UTF-8 among them, are kept.
std::string escapeMarkup(std::string_view text);

}  // namespace linework::models
