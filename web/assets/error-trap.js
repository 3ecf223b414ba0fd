// window.onerror into the page, so that a headless browser's DOM shows any script error.
window.furrowErrors = [];
window.addEventListener('error', function (e) {
  window.furrowErrors.push(String(e.message));
  var el = document.getElementById('js-errors');
  if (el) { el.hidden = false; el.textContent = window.furrowErrors.join('\n'); }
});
