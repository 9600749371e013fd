// The 3D explorer's page script (sent by server/scene/figures.py at connect, like plotly-serial.js).
//
// 1. A slider's number box is read-only while its slider is disabled: viser 1.1 disables only the
//    slider's track, so a following student could still type k = 500 into the box beside it (the
//    server refuses such a change too; this makes the box look and act locked).
// 2. This browser's key: a random 128-bit hex string kept in the page's localStorage, handed to the
//    server through the "browser key" text box (hidden here). The server keeps the role of the browser
//    under that key (teacher, follower), so a reload keeps it; a wrong-code lockout is kept under it too.
(function () {
  "use strict";
  if (window.__cablelinkExplorerPage) return;
  window.__cablelinkExplorerPage = true;
  var STORE = "cablelink-explorer-key";
  var LABEL = "browser key";

  function newKey() {
    var bytes = new Uint8Array(16);
    (window.crypto || window.msCrypto).getRandomValues(bytes);
    return Array.prototype.map.call(bytes, function (b) { return ("0" + b.toString(16)).slice(-2); }).join("");
  }

  var key = null;
  try { key = window.localStorage.getItem(STORE); } catch (e) { key = null; }
  if (!key || !/^[0-9a-f]{32}$/.test(key)) {
    key = newKey();
    try { window.localStorage.setItem(STORE, key); } catch (e) { /* private mode: a key for this page only */ }
  }
  var setValue = Object.getOwnPropertyDescriptor(window.HTMLInputElement.prototype, "value").set;
  var sentTo = null;              // the key box the key was typed into (a new page build has a new box)

  function rowOf(label) {
    var node = label;
    while (node && node !== document.body) {
      if (node.querySelector && node.querySelector("input")) return node;
      node = node.parentElement;
    }
    return null;
  }

  function lockNumberBoxes() {
    var sliders = document.querySelectorAll(".mantine-Slider-root");
    for (var i = 0; i < sliders.length; i++) {
      var slider = sliders[i];
      var row = slider.parentElement;
      var box = row ? row.querySelector(".mantine-NumberInput-input") : null;
      if (!box) continue;
      // Mantine marks a disabled slider's track (not its root) with data-disabled
      var track = slider.querySelector(".mantine-Slider-trackContainer");
      var locked = !!(track && track.hasAttribute("data-disabled"));
      if (box.disabled !== locked) { box.disabled = locked; box.readOnly = locked; }
    }
  }

  function handKey() {
    var labels = document.querySelectorAll("label");
    for (var i = 0; i < labels.length; i++) {
      if (labels[i].textContent.trim() !== LABEL) continue;
      var row = rowOf(labels[i]);
      if (!row) continue;
      row.style.display = "none";
      var input = row.querySelector("input");
      if (input && (sentTo !== input || input.value !== key)) {
        sentTo = input;
        setValue.call(input, key);
        input.dispatchEvent(new Event("input", { bubbles: true }));
      }
    }
  }

  function sync() {
    try { lockNumberBoxes(); handKey(); } catch (e) { /* never break the page */ }
  }

  new MutationObserver(sync).observe(document.body, {
    subtree: true, childList: true, attributes: true, attributeFilter: ["data-disabled"],
  });
  sync();
})();
