// The daemon's API from a page: every call carries the page's token, when the server wants one.
var furrowApi = (function () {
  var tok = new URLSearchParams(location.search).get('token');
  return function (p) { return tok ? p + (p.indexOf('?') < 0 ? '?' : '&') + 'token=' + encodeURIComponent(tok) : p; };
})();
