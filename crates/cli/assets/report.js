// hoverlab's report pages: every <script class="chart-data"> becomes an interactive uPlot chart
// (drag to zoom the x axis, wheel to zoom, shift-drag to pan, double-click to reset, click a
// legend entry to hide or show its series, values on hover), and every table sorts by a click
// on its header. Runs offline: uPlot is inlined in the page.
(function () {
  "use strict";
  var PALETTE = ["#000000", "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
    "#8c564b", "#e377c2", "#7f7f7f", "#17becf"];
  var charts = [];

  function color(i) { return PALETTE[i % PALETTE.length]; }

  // wheel zoom around the cursor and shift-drag pan, on the x scale
  function zoomPan() {
    return {
      hooks: {
        ready: function (u) {
          var over = u.over;
          over.addEventListener("wheel", function (e) {
            e.preventDefault();
            var x = u.scales.x, min = x.min, max = x.max;
            if (min == null || max == null) return;
            var at = u.posToVal(u.cursor.left, "x");
            var f = e.deltaY < 0 ? 0.8 : 1.25;
            u.setScale("x", { min: at - (at - min) * f, max: at + (max - at) * f });
          }, { passive: false });
          over.addEventListener("mousedown", function (e) {
            if (!e.shiftKey) return;
            e.stopPropagation();
            var x0 = e.clientX, min = u.scales.x.min, max = u.scales.x.max;
            var per = (max - min) / over.clientWidth;
            function move(m) {
              var d = (m.clientX - x0) * per;
              u.setScale("x", { min: min - d, max: max - d });
            }
            function up() {
              document.removeEventListener("mousemove", move);
              document.removeEventListener("mouseup", up);
            }
            document.addEventListener("mousemove", move);
            document.addEventListener("mouseup", up);
          }, true);
        }
      }
    };
  }

  // grouped bars: series s of n drawn at x = category ± offset
  function groupedBars(n) {
    return function (u, si) {
      var ys = u.data[si], xs = u.data[0], p = new Path2D();
      var slot = Math.abs(u.valToPos(1, "x", true) - u.valToPos(0, "x", true));
      var w = 0.8 * slot / n, k = si - 1;
      var y0 = u.valToPos(0, "y", true);
      for (var i = 0; i < xs.length; i++) {
        if (ys[i] == null) continue;
        var cx = u.valToPos(xs[i], "x", true) - 0.4 * slot + k * w;
        var y = u.valToPos(ys[i], "y", true);
        p.rect(cx, Math.min(y, y0), w * 0.92, Math.abs(y0 - y));
      }
      return { stroke: p, fill: p };
    };
  }

  // x-y mode: the cursor's position and the nearest point of every shown series
  function readout(el) {
    return {
      hooks: {
        setCursor: function (u) {
          var l = u.cursor.left, t = u.cursor.top;
          if (l == null || l < 0) { el.textContent = ""; return; }
          var parts = ["x " + u.posToVal(l, "x").toPrecision(4) + ", y " + u.posToVal(t, "y").toPrecision(4)];
          for (var s = 1; s < u.series.length; s++) {
            if (!u.series[s].show) continue;
            var xs = u.data[s][0], ys = u.data[s][1], best = -1, bd = Infinity;
            for (var i = 0; i < xs.length; i++) {
              if (xs[i] == null || ys[i] == null) continue;
              var dx = u.valToPos(xs[i], "x") - l, dy = u.valToPos(ys[i], "y") - t, d = dx * dx + dy * dy;
              if (d < bd) { bd = d; best = i; }
            }
            if (best >= 0 && bd < 400) parts.push(u.series[s].label + ": (" + (+xs[best]).toPrecision(4) + ", " + (+ys[best]).toPrecision(4) + ")");
          }
          el.textContent = parts.join("   ");
        }
      }
    };
  }

  function build(holder, c) {
    var width = Math.max(320, Math.min(960, holder.clientWidth || 900));
    var opts = {
      title: c.title, width: width, height: 380,
      scales: { x: { time: false } },
      axes: [{ label: c.x_label }, { label: c.y_label }],
      cursor: { drag: { x: true, y: false } },
      plugins: [zoomPan()],
      series: [{}]
    };
    var data;
    if (c.kind === "bars") {
      data = [c.xs[0]].concat(c.series.map(function (s) { return s.y; }));
      var last = c.categories.length - 1;
      // the whole set of groups at first; a zoom (drag, wheel) keeps what was asked for. The
      // first call has the data's range, 0 to last, except for a single group, whose range
      // uPlot widens from (0, 0) to (0, 100) before asking (which put its bars at the left edge)
      opts.scales.x = { time: false, range: function (u, min, max) {
        var all = min === 0 && (max === last || (last === 0 && max === 100));
        return all ? [-0.6, last + 0.6] : [min, max];
      } };
      opts.scales.y = { range: function (u, min, max) { return [0, max * 1.08 || 1]; } };
      opts.axes[0] = {
        label: c.x_label, splits: function () { return c.xs[0]; },
        values: function (u, splits) { return splits.map(function (v) { return c.categories[Math.round(v)] || ""; }); },
        rotate: -30, size: 90
      };
      opts.series[0] = { label: "recording", value: function (u, v) { return v == null ? "" : (c.categories[Math.round(v)] || ""); } };
      c.series.forEach(function (s, i) {
        opts.series.push({ label: s.label, show: !s.hidden, stroke: color(i + 1), fill: color(i + 1), width: 0,
          paths: groupedBars(c.series.length), points: { show: false } });
      });
    } else if (c.kind === "xy") {
      opts.mode = 2;
      var ro = document.createElement("div");
      ro.className = "readout";
      holder.appendChild(ro);
      opts.plugins.push(readout(ro));
      opts.cursor = { drag: { x: true, y: true }, points: { show: false } };
      data = [null].concat(c.series.map(function (s) { return [c.xs[s.x], s.y]; }));
      c.series.forEach(function (s, i) {
        opts.series.push({ label: s.label, show: !s.hidden, stroke: color(i + 1), fill: s.points ? color(i + 1) : undefined,
          paths: s.points ? uPlot.paths.points() : uPlot.paths.linear(), points: { show: s.points, size: 6 } });
      });
    } else {
      var sameX = c.series.every(function (s) { return s.x === 0; });
      if (sameX) {
        data = [c.xs[0]].concat(c.series.map(function (s) { return s.y; }));
      } else {
        data = uPlot.join(c.series.map(function (s) { return [c.xs[s.x], s.y]; }),
          c.series.map(function () { return [0, 1]; }));
      }
      opts.series[0] = { label: c.x_label };
      c.series.forEach(function (s, i) {
        var spec = { label: s.label, show: !s.hidden, stroke: color(i), width: 1, spanGaps: !sameX && !s.points };
        if (s.points) {
          spec.paths = function () { return null; };
          spec.points = { show: true, size: 6, stroke: color(i), fill: color(i) };
        }
        opts.series.push(spec);
      });
    }
    var u = new uPlot(opts, data, holder);
    holder.setAttribute("data-rendered", "1");
    charts.push(u);
    return u;
  }

  function sortable(table) {
    var head = table.tHead ? table.tHead.rows[0] : table.rows[0];
    if (!head) return;
    Array.prototype.forEach.call(head.cells, function (th, col) {
      th.style.cursor = "pointer";
      th.title = "sort";
      th.addEventListener("click", function () {
        var body = table.tBodies[0];
        var rows = Array.prototype.slice.call(body.rows);
        var dir = th.getAttribute("data-dir") === "asc" ? -1 : 1;
        Array.prototype.forEach.call(head.cells, function (h) { h.removeAttribute("data-dir"); });
        th.setAttribute("data-dir", dir === 1 ? "asc" : "desc");
        function key(r) {
          var t = (r.cells[col] ? r.cells[col].textContent : "").trim();
          var n = parseFloat(t.replace("−", "-"));
          return isNaN(n) ? t : n;
        }
        rows.sort(function (a, b) {
          var x = key(a), y = key(b);
          if (typeof x === "number" && typeof y === "number") return dir * (x - y);
          return dir * String(x).localeCompare(String(y));
        });
        rows.forEach(function (r) { body.appendChild(r); });
      });
    });
  }

  // one broken figure must not take the others with it: it is reported and the rest are drawn
  document.querySelectorAll("script.chart-data").forEach(function (s) {
    var holder = document.getElementById(s.getAttribute("data-for"));
    try {
      build(holder, JSON.parse(s.textContent));
    } catch (e) {
      charts.push(null);
      console.error("figure " + s.getAttribute("data-for") + " could not be drawn: " + e);
    }
  });
  document.querySelectorAll("table").forEach(sortable);
  window.hoverlabCharts = charts;
})();
