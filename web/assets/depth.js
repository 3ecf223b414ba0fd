(function () {
  var api = furrowApi;
  var status = document.getElementById('window-status');
  function send(run, method, body) {
    status.textContent = 'saving the window of run ' + run + '...';
    var init = {method: method, headers: {'Content-Type': 'application/json'}};
    if (body) init.body = JSON.stringify(body);
    return fetch(api('/api/runs/' + run + '/steady'), init).then(function (r) {
      return r.json().then(function (j) {
        if (!r.ok) throw new Error(j.error || ('HTTP ' + r.status));
        location.reload();
      });
    }).catch(function (e) { status.textContent = 'run ' + run + ': ' + e.message; });
  }
  function formOf(run) { return document.querySelector('form.window[data-run="' + run + '"]'); }
  // The form is on the chart's axis (since the run's entry); the API takes the run's own time.
  function post(run) {
    var f = formOf(run);
    function runTime(name) { return parseFloat(f.elements[name].value) / (+f.dataset.scale) + (+f.dataset.offset); }
    return send(run, 'POST', {start_s: runTime('start_s'), end_s: runTime('end_s')});
  }
  Array.prototype.forEach.call(document.querySelectorAll('form.window'), function (f) {
    f.addEventListener('submit', function (ev) { ev.preventDefault(); post(f.dataset.run); });
    f.querySelector('button.reset').addEventListener('click', function (ev) { ev.preventDefault(); send(f.dataset.run, 'DELETE'); });
  });
  var svg = document.getElementById('depth-chart');
  if (!svg) return;
  var xlo = +svg.dataset.xLo, xhi = +svg.dataset.xHi, left = +svg.dataset.plotLeft, pw = +svg.dataset.plotWidth;
  function userX(ev) {
    var pt = svg.createSVGPoint();
    pt.x = ev.clientX; pt.y = ev.clientY;
    return pt.matrixTransform(svg.getScreenCTM().inverse()).x;
  }
  Array.prototype.forEach.call(svg.querySelectorAll('g.handle'), function (h) {
    var dragging = false, px = null;
    h.addEventListener('pointerdown', function (ev) { dragging = true; h.setPointerCapture(ev.pointerId); ev.preventDefault(); });
    h.addEventListener('pointermove', function (ev) {
      if (!dragging) return;
      px = Math.max(left, Math.min(left + pw, userX(ev)));
      h.setAttribute('transform', 'translate(' + px.toFixed(1) + ' 0)');
    });
    h.addEventListener('pointerup', function () {
      if (!dragging) return;
      dragging = false;
      if (px === null) return;
      var x = xlo + (px - left) / pw * (xhi - xlo);
      var f = formOf(h.dataset.run);
      f.elements[h.dataset.edge === 'start' ? 'start_s' : 'end_s'].value = x.toFixed(3);
      post(h.dataset.run);
    });
  });
})();
