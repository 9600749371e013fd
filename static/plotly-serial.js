// One Plotly call at a time per figure, in the 3D explorer's page (sent by server/scene.py before the
// first figure; viser's plot component calls the global Plotly).
//
// Why: viser's plot component calls Plotly.react on every figure update and Plotly.purge when it
// unmounts (a panel re-laid out, a plot re-rendered), without waiting for the previous draw. A draw
// of plotly.js ends asynchronously (the auto-margin redraw, then emitAfterPlot in a promise); a
// purge in between deletes the figure's _fullLayout under it, and the pending step fails with
// "Cannot read properties of undefined (reading '_redrawFromAutoMarginCount')" (plotly.js issue
// 5159; dash-core-components 672). So here, per graph div:
//   * a draw (react, newPlot) waits for the one in progress; of the updates that arrive meanwhile
//     only the latest is drawn (each is a whole figure: the earlier ones are superseded);
//   * a purge during a draw is done when that draw has ended, and drops the updates still waiting.
(function () {
  "use strict";
  if (window.__cablelinkPlotlySerial) return;
  window.__cablelinkPlotlySerial = true;

  function serialise(P) {
    if (!P || P.__cablelinkSerial) return P;
    var react = P.react, newPlot = P.newPlot, purge = P.purge;
    var figures = new WeakMap();      // graph div -> {busy, next, waiters, purge}

    function stateOf(gd) {
      var s = figures.get(gd);
      if (!s) {
        s = {busy: false, next: null, waiters: [], purge: false};
        figures.set(gd, s);
      }
      return s;
    }

    function start(gd, s, draw) {
      s.busy = true;
      var done;
      try {
        done = Promise.resolve(draw());
      } catch (err) {
        done = Promise.reject(err);
      }
      var settle = function () {
        if (s.purge) {                       // the figure went away during the draw
          s.busy = false;
          s.purge = false;
          figures.delete(gd);
          purge.call(P, gd);
        } else if (s.next) {                 // the latest update that waited
          var next = s.next, waiters = s.waiters;
          s.next = null;
          s.waiters = [];
          start(gd, s, next).then(function (v) { waiters.forEach(function (w) { w.resolve(v); }); },
                                  function (e) { waiters.forEach(function (w) { w.reject(e); }); });
        } else {
          s.busy = false;
        }
      };
      done.then(settle, settle);
      return done;
    }

    function queued(fn) {
      return function (gd) {
        var args = arguments, self = this;
        var node = typeof gd === "string" ? document.getElementById(gd) : gd;
        if (!node) return fn.apply(self, args);
        var draw = function () { return fn.apply(self, args); };
        var s = stateOf(node);
        if (!s.busy) return start(node, s, draw);
        s.purge = false;                     // drawn again before the purge: keep it
        s.next = draw;
        return new Promise(function (resolve, reject) { s.waiters.push({resolve: resolve, reject: reject}); });
      };
    }

    P.react = queued(react);
    P.newPlot = queued(newPlot);
    P.purge = function (gd) {
      var node = typeof gd === "string" ? document.getElementById(gd) : gd;
      var s = node ? figures.get(node) : undefined;
      if (s && s.busy) {
        s.purge = true;
        s.next = null;
        s.waiters.forEach(function (w) { w.resolve(node); });
        s.waiters = [];
        return node;
      }
      return purge.apply(this, arguments);
    };
    P.__cablelinkSerial = true;
    return P;
  }

  // viser defines window.Plotly by running plotly.min.js after this script: wrap it when it is set
  var current = window.Plotly;
  if (current) {
    window.Plotly = serialise(current);
    return;
  }
  Object.defineProperty(window, "Plotly", {
    configurable: true,
    enumerable: true,
    get: function () { return current; },
    set: function (value) { current = serialise(value); },
  });
})();
