(function () {
  var api = furrowApi;
  function set(id, v) { document.getElementById(id).textContent = v; }
  var SPAN = 20;  // seconds of draft on the chart
  var svg = document.getElementById('live-chart'), path = document.getElementById('live-path');
  var gx = document.getElementById('live-xticks'), gy = document.getElementById('live-yticks');
  var L = +svg.dataset.plotLeft, T = +svg.dataset.plotTop, W = +svg.dataset.plotWidth, H = +svg.dataset.plotHeight;
  var pts = [], run, sum = 0, n = 0, events = 0, dirty = false;
  function ticks(lo, hi, k) {
    var raw = (hi - lo) / k, mag = Math.pow(10, Math.floor(Math.log10(raw))), step = mag;
    [1, 2, 5, 10].some(function (m) { step = m * mag; return step >= raw; });
    var out = [];
    for (var v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(v);
    return {v: out, step: step};
  }
  function text(g, x, y, s, anchor) {
    var e = document.createElementNS(svg.namespaceURI, 'text');
    e.setAttribute('x', x); e.setAttribute('y', y); e.setAttribute('text-anchor', anchor); e.textContent = s;
    g.appendChild(e);
  }
  function draw() {
    if (!pts.length) return;
    var t1 = pts[pts.length - 1][0], t0 = t1 - SPAN, lo = 0, hi = 1;
    pts.forEach(function (p) { lo = Math.min(lo, p[1]); hi = Math.max(hi, p[1]); });
    var ty = ticks(lo, hi * 1.05, 5);
    lo = Math.floor(lo / ty.step) * ty.step; hi = Math.ceil(hi * 1.05 / ty.step) * ty.step;
    function X(t) { return L + (t - t0) / SPAN * W; }
    function Y(v) { return T + H - (v - lo) / (hi - lo) * H; }
    var d = '';
    pts.forEach(function (p, i) { d += (i ? 'L' : 'M') + X(p[0]).toFixed(1) + ',' + Y(p[1]).toFixed(1); });
    path.setAttribute('d', d);
    gx.textContent = ''; gy.textContent = '';
    ticks(t0, t1, 8).v.forEach(function (t) { if (t >= t0) text(gx, X(t).toFixed(1), T + H + 18, t.toFixed(0), 'middle'); });
    ticks(lo, hi, 5).v.forEach(function (v) { text(gy, L - 8, (Y(v) + 4).toFixed(1), v.toFixed(0), 'end'); });
  }
  var es = new EventSource(api('/api/live'));
  es.onopen = function () { set('stream', 'open'); };
  es.onerror = function () { set('stream', 'reconnecting'); };
  es.addEventListener('sample', function (e) {
    var s = JSON.parse(e.data);
    if (s.run_id !== run) { run = s.run_id; sum = 0; n = 0; pts = []; }
    if (pts.length && s.t_s < pts[pts.length - 1][0]) pts = [];
    pts.push([s.t_s, s.draft_n]);
    while (pts.length && pts[0][0] < s.t_s - SPAN) pts.shift();
    sum += s.draft_n; n += 1; events += 1;
    set('value', s.draft_n.toFixed(0));
    set('mean', (sum / n).toFixed(0));
    set('mean-count', n);
    set('events', events);
    set('run', run === null ? 'none (between runs)' : String(run));
    dirty = true;
  });
  setInterval(function () { if (dirty) { dirty = false; draw(); } }, 100);
  function poll() {
    fetch(api('/api/status')).then(function (r) { return r.json(); }).then(function (s) {
      set('link', s.link ? s.link.state + (s.link.last_error ? ' (' + s.link.last_error + ')' : '') : 'no source');
      var c = s.open_run ? s.open_run.counters : s.counters;
      set('frames-lost', c ? c.frames_lost : '?');
      set('rate', s.frames_per_s !== undefined ? s.frames_per_s.toFixed(0) : '?');
    }).catch(function () { set('link', 'daemon not answering'); }).then(function () { setTimeout(poll, 1000); });
  }
  poll();
})();
