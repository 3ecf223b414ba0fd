// The daemon's API from a page. A daemon with a token keeps it in an HttpOnly cookie that the
// browser sends with every same-origin call (docs/api.md, "Token"), so a page never holds it
// and no URL carries it.
var furrowApi = function (p) { return p; };
