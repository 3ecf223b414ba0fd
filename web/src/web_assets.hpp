#pragma once
// The report pages' style sheet and scripts, kept as files in web/assets/ (so they can be read
// and linted as what they are) and compiled in at build time (so a page needs no file and no
// network).
namespace furrow::web::assets {
extern const char* const report_css;
extern const char* const error_trap_js;  // window errors into the page, for headless tests
extern const char* const api_js;         // furrowApi(path): the page's token on every call
extern const char* const depth_js;       // the depth report's window handles and forms
extern const char* const live_js;        // the live page's chart and status
}  // namespace furrow::web::assets
