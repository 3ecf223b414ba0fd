// The live page: the open run's five channels, back-filled from the store, then fed by the
// live stream; the header and the link from /api/status; start and stop through the API.
(function () {
  var api = furrowApi;
  function $(id) { return document.getElementById(id); }
  function set(id, v) { $(id).textContent = v; }
  var SPAN = 20;            // seconds of stream between runs; a run is drawn from its start, at least this wide
  var MAX_POINTS = 6000;    // points a trace keeps: past it, every other one is let go
  // Columns of a point: t_s, then one per channel (the order of /api/runs/{id}/samples).
  var CH = ['top', 'left', 'right', 'draft', 'vertical'].map(function (k, i) {
    return {key: k, col: i + 1, path: $('trace-' + k), box: document.querySelector('#channels input[data-channel="' + k + '"]')};
  });
  var svg = $('live-chart'), gx = $('live-xticks'), gy = $('live-yticks');
  var L = +svg.dataset.plotLeft, T = +svg.dataset.plotTop, W = +svg.dataset.plotWidth, H = +svg.dataset.plotHeight;
  // The run shown (null between runs; undefined before the first word from the daemon), its
  // row, its points, and the live events held back while its back-fill is on the way.
  var run, info = null, pts = [], lastT = -Infinity, sum = 0, n = 0, held = null, dirty = false;
  var events = 0, streamOpen = false, everOpen = false, status = null, counts = [], generation = 0;
  // For tests: how many points the back-fill gave and the stream added to it, and their times.
  window.furrowLive = {backfilled: null, joined: 0, times: function () { return pts.map(function (p) { return p[0]; }); }};

  function rowOf(s) { return [s.t_s, s.force_n[0], s.force_n[1], s.force_n[2], s.draft_n, s.vertical_n]; }
  function add(p) {
    if (!(p[0] > lastT)) return false;  // a sample the back-fill already had
    pts.push(p); lastT = p[0]; sum += p[4]; n += 1; dirty = true;
    if (run === null) { while (pts.length && pts[0][0] < lastT - SPAN) pts.shift(); }
    else if (pts.length > MAX_POINTS) pts = pts.filter(function (q, i) { return i % 2 === 0 || i === pts.length - 1; });
    return true;
  }
  // A live event after the back-fill: joined to it unless the back-fill had it already.
  function join(s) { if (add(rowOf(s)) && run !== null) window.furrowLive.joined += 1; }
  function reset() { pts = []; lastT = -Infinity; sum = 0; n = 0; dirty = true; }

  function backfill(id) {
    var mine = ++generation;  // only the newest back-fill is joined
    held = [];
    set('backfill', 'Reading run ' + id + "'s samples from the database...");
    fetch(api('/api/runs/' + id + '/samples?max_points=' + MAX_POINTS)).then(answer).then(function (b) {
      if (run !== id || mine !== generation) return;
      info = b.run; reset();
      b.points.forEach(add);
      var late = held; held = null;
      window.furrowLive.backfilled = b.points.length;
      window.furrowLive.joined = 0;
      late.forEach(function (s) { if (s.run_id === id) join(s); });
      set('backfill', b.points.length + ' of the run\'s ' + b.sample_count + ' samples so far came from the database' +
          (b.step > 1 ? ' (every ' + b.step + 'th)' : '') + '; the live stream goes on from ' +
          (b.points.length ? b.points[b.points.length - 1][0].toFixed(2) + ' s' : 'the start') + '.');
      dirty = false; draw(); header();
    }).catch(function (e) {
      if (mine !== generation) return;
      held = null;
      set('backfill', 'The run\'s samples could not be read: ' + e.message);
    });
  }
  // The run shown becomes `id`: its back-fill first (live events wait for it), none between runs.
  function show(id, force) {
    if (id === run && !force) return;
    run = id; info = null; held = null; generation += 1; reset();
    if (id !== null) backfill(id);
    else set('backfill', 'No run is open: the last ' + SPAN + ' s of the stream, without a tare.');
    header();
  }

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
    var shown = CH.filter(function (c) { return c.box.checked; });
    CH.forEach(function (c) { c.path.style.display = c.box.checked ? '' : 'none'; });
    if (!pts.length) { CH.forEach(function (c) { c.path.setAttribute('d', ''); c.path.dataset.points = 0; }); return; }
    var t1 = run === null ? lastT : Math.max(SPAN, lastT), t0 = run === null ? t1 - SPAN : Math.min(0, pts[0][0]);
    var lo = 0, hi = 1;
    pts.forEach(function (p) { shown.forEach(function (c) { lo = Math.min(lo, p[c.col]); hi = Math.max(hi, p[c.col]); }); });
    var ty = ticks(lo, hi, 5);
    lo = Math.floor(lo / ty.step) * ty.step; hi = Math.ceil(hi / ty.step) * ty.step;
    if (hi <= lo) hi = lo + 1;
    function X(t) { return L + (t - t0) / (t1 - t0) * W; }
    function Y(v) { return T + H - (v - lo) / (hi - lo) * H; }
    CH.forEach(function (c) {
      var d = [];
      pts.forEach(function (p, i) { d.push((i ? 'L' : 'M') + X(p[0]).toFixed(1) + ',' + Y(p[c.col]).toFixed(1)); });
      c.path.setAttribute('d', d.join(''));
      c.path.dataset.points = pts.length;
    });
    gx.textContent = ''; gy.textContent = '';
    ticks(t0, t1, 8).v.forEach(function (t) { if (t >= t0) text(gx, X(t).toFixed(1), T + H + 18, String(+t.toFixed(1)), 'middle'); });
    ticks(lo, hi, 5).v.forEach(function (v) { text(gy, L - 8, (Y(v) + 4).toFixed(1), v.toFixed(0), 'end'); });
    set('live-xlabel', run === null ? 'sample time of the stream / s (last ' + SPAN + ' s, no run open)' : 'sample time of the run / s');
  }
  CH.forEach(function (c) {
    c.box.addEventListener('change', function () { c.path.style.display = c.box.checked ? '' : 'none'; dirty = true; });
  });

  function clock(iso) {
    var d = new Date(iso);
    function two(x) { return (x < 10 ? '0' : '') + x; }
    return two(d.getHours()) + ':' + two(d.getMinutes()) + ':' + two(d.getSeconds());
  }
  function elapsedS() { return info ? (Date.now() - Date.parse(info.started_at)) / 1000 : null; }
  function duration(s) {
    if (s < 60) return s.toFixed(1) + ' s';
    var m = Math.floor(s / 60);
    return m + ' min ' + (s - 60 * m).toFixed(0) + ' s';
  }
  // What the header says of the run shown and of the daemon's last status.
  function header() {
    var open = status && status.open_run && status.open_run.id === run ? status.open_run : null;
    set('run', run === null || run === undefined ? 'none open' : String(run));
    set('run-name', info ? info.name : run ? 'run ' + run : 'no run open');
    set('run-depth', info ? String(info.depth_setpoint_mm) : '\u2013');
    set('run-repeat', info ? String(info.repeat) : '\u2013');
    set('run-speed', info ? String(info.speed_setpoint_mps) : '\u2013');
    var e = elapsedS();
    set('elapsed', e === null ? '\u2013' : duration(Math.max(0, e)));
    var w = info ? info.tare_window_s : null;
    set('tare', !open ? '\u2013' : open.tare_done ? 'done' + (w ? ' (' + w + ' s window)' : '')
        : w ? 'implement lifted, ' + Math.max(0, w - e).toFixed(1) + ' s left of ' + w + ' s'
        : "taring (the calibration's window)");
    set('frames-lost', open ? String(open.counters.frames_lost) : '\u2013');
    set('value', pts.length ? pts[pts.length - 1][4].toFixed(0) : '\u2013');
    set('mean', n ? (sum / n).toFixed(0) : '\u2013');
    set('mean-count', n);
  }
  // The open run's samples over the last few polls; between runs, the daemon's frames a second.
  function rate(s) {
    var now = performance.now();
    if (!s.open_run) { counts = []; set('rate-what', 'frames/s, no run open'); set('rate', s.frames_per_s.toFixed(0)); return; }
    // Counted once the tare is done: the samples it held back come all at once.
    if (s.open_run.tare_done) counts.push([now, s.open_run.id, s.open_run.samples]);
    counts = counts.filter(function (c) { return c[1] === s.open_run.id && c[0] > now - 5500; });
    var a = counts[0], b = counts[counts.length - 1];
    set('rate-what', "the run's samples");
    set('rate', a && b[0] - a[0] > 1900 && b[2] > a[2] ? ((b[2] - a[2]) / (b[0] - a[0]) * 1000).toFixed(0) : '\u2013');
  }
  // The link as it is now; an earlier error apart, with its time.
  function link(l) {
    if (!l || l.state === 'none') { set('link', 'no source'); set('link-since', ''); set('link-error', ''); return; }
    set('link', l.state);
    set('link-since', 'since ' + clock(l.state_since));
    var err = l.last_error ? l.last_error + (l.last_error_at ? ' (at ' + clock(l.last_error_at) + ')' : '') : '';
    set('link-error', !err ? '' : l.state === 'down' ? err : 'earlier error, before ' + clock(l.state_since) + ': ' + err);
  }
  function poll(force) {
    return fetch(api('/api/status')).then(answer).then(function (s) {
      status = s;
      link(s.link);
      rate(s);
      // A back-fill only once the stream is subscribed: nothing falls between the two.
      if (streamOpen) show(s.open_run ? s.open_run.id : null, force);
      header();
    }).catch(function (e) { set('link', 'daemon not answering'); set('link-error', e.message); });
  }
  (function tick() { poll(false).then(function () { setTimeout(tick, 1000); }); })();

  var es = new EventSource(api('/api/live'));
  // Once subscribed, the open run is back-filled; after a reconnect, again (what was missed).
  es.onopen = function () { streamOpen = true; set('stream', 'open'); poll(everOpen); everOpen = true; };
  es.onerror = function () { streamOpen = false; set('stream', 'reconnecting'); };
  es.addEventListener('sample', function (e) {
    var s = JSON.parse(e.data);
    events += 1;
    set('events', events);
    if (s.run_id !== run) show(s.run_id, false);
    if (held) { held.push(s); return; }
    if (run === null && s.t_s < lastT) reset();  // the stream's clock started again
    join(s);
  });
  setInterval(function () {
    if (dirty) { dirty = false; draw(); }
    header();
  }, 200);

  // ---- start and stop: the daemon checks every field and its message is shown as it is
  function answer(r) {
    return r.json().catch(function () { return {}; }).then(function (j) {
      if (r.ok) return j;
      var msg = (j.error || r.statusText) + ' (' + r.status + ')';
      if (r.status === 401) msg += ': open the page once as /report/live?token=TOKEN';
      throw new Error(msg);
    });
  }
  function say(msg, bad) { var p = $('control-status'); p.textContent = msg; p.className = bad ? 'err' : 'note'; }
  function post(path, body) {
    var o = {method: 'POST'};
    if (body) { o.headers = {'Content-Type': 'application/json'}; o.body = JSON.stringify(body); }
    return fetch(api(path), o).then(answer);
  }
  // A field as typed: empty is left out, a number is sent as one, anything else as text (the
  // daemon names the field that is not a number).
  function value(id) {
    var v = $(id).value.trim();
    if (v === '') return undefined;
    return isFinite(Number(v)) ? Number(v) : v;
  }
  $('run-form').addEventListener('submit', function (e) {
    e.preventDefault();
    var body = {};
    [['f-depth', 'depth_setpoint_mm'], ['f-speed', 'speed_setpoint_mps'], ['f-repeat', 'repeat'], ['f-tare', 'tare_window_s']]
      .forEach(function (f) { var v = value(f[0]); if (v !== undefined) body[f[1]] = v; });
    ['name', 'notes'].forEach(function (k) { var v = $('f-' + k).value.trim(); if (v) body[k] = v; });
    say('Starting...');
    post('/api/runs', body).then(function (r) { say('Run ' + r.id + ' (' + r.name + ') started.'); poll(false); })
      .catch(function (err) { say('Not started: ' + err.message, true); });
  });
  $('stop').addEventListener('click', function () {
    say('Stopping...');
    fetch(api('/api/status')).then(answer).then(function (s) {
      if (!s.open_run) throw new Error('no run is open');
      return post('/api/runs/' + s.open_run.id + '/stop');
    }).then(function (r) {
      say('Run ' + r.id + ' (' + r.name + ') stopped: ' + r.sample_count + ' samples' +
          (r.mean_draft_n !== null ? ', steady draft ' + r.mean_draft_n.toFixed(0) + ' N' : '') + '.');
      poll(false);
    }).catch(function (err) { say('Not stopped: ' + err.message, true); });
  });
})();
