/* The flown track layer of the map page (gcs_planner.mapview.track): the positions the
   flight watch heard, one line per run of the same AGL band, the lowest AGL en route and
   the farthest from the plan marked, a legend of the bands and the flight's summary.
   Loads nothing. */
(function () {
  "use strict";
  var g = window.gcsMap;
  var t = JSON.parse(document.getElementById("extra-track").textContent);
  var s = t.summary;
  var style = document.createElement("style");
  style.textContent = "#track-summary { padding: 5px 10px; background: #eceff1;" +
    " border-bottom: 1px solid #cfd8dc; } #track-summary span { margin-right: 14px;" +
    " white-space: nowrap; } #track-summary .ok { color: #2e7d32; font-weight: bold; }" +
    " #track-summary .bad { color: #c62828; font-weight: bold; white-space: normal; }" +
    " .track-icon { font-size: 20px; line-height: 20px; text-shadow: 0 0 3px #fff;" +
    " margin-left: -8px !important; margin-top: -18px !important; }" +
    " .track-low-icon { color: #6a1b9a; } .track-dev-icon { color: #ef6c00; }" +
    " .track-end-icon { color: #263238; }";
  document.head.appendChild(style);

  var fmt = g.fmt, esc = g.esc;
  function colour(band) { return band < 0 ? t.no_dem_colour : t.bands[band].colour; }

  // a pale casing under the whole track, so it stands out from the planned legs
  var casing = [];
  for (var c = 0; c < t.lat.length; c++) { casing.push([t.lat[c], t.lon[c]]); }
  if (casing.length > 1) {
    L.polyline(casing, { color: "#ffffff", weight: 9, opacity: 0.85, interactive: false,
      className: "track-casing" }).addTo(g.map);
  }
  // one polyline per run of positions in the same band, joined to the next run
  var bounds = L.latLngBounds([]);
  var runs = 0;
  var start = 0;
  for (var i = 1; i <= t.lat.length; i++) {
    if (i < t.lat.length && t.band[i] === t.band[start]) { continue; }
    var pts = [];
    for (var k = start; k <= Math.min(i, t.lat.length - 1); k++) {
      pts.push([t.lat[k], t.lon[k]]);
    }
    if (pts.length > 1 || t.lat.length === 1) {
      var line = L.polyline(pts, { color: colour(t.band[start]), weight: 5, opacity: 1,
        className: "track-line" }).addTo(g.map);
      line.bindTooltip("flown: " + fmt(t.agl[start], 1) + " m above our DEM at the start of " +
        "this stretch", { sticky: true });
      bounds.extend(line.getBounds());
      runs += 1;
    }
    start = i;
  }

  function mark(at, cls, glyph, title, html) {
    if (!at) { return; }
    L.marker(at, { icon: L.divIcon({ className: "track-icon " + cls, html: glyph,
      iconSize: [16, 20] }), title: title, zIndexOffset: 1500 }).bindPopup(html).addTo(g.map);
  }
  var n = t.lat.length;
  if (n) {
    mark([t.lat[n - 1], t.lon[n - 1]], "track-end-icon", "\u25A0", "where the track ends",
      "<b>track ends</b><br>" + fmt(t.amsl[n - 1], 1) + " m AMSL, " + fmt(t.agl[n - 1], 1) +
      " m above our DEM");
  }
  mark(s.lowest_at, "track-low-icon", "\u25BC", "lowest AGL flown",
    "<b>lowest AGL en route " + fmt(s.lowest_agl_m, 2) + " m</b>");
  mark(s.deviation_at, "track-dev-icon", "\u25C6", "farthest from the plan",
    "<b>farthest from the planned path: " + fmt(s.max_deviation_m, 1) + " m</b>");
  if (bounds.isValid()) {
    var all = bounds;
    if (g.data.path.length) { all = bounds.extend(L.latLngBounds(g.data.path)); }
    g.map.fitBounds(all.pad(0.05));
  }

  // the summary, between the header and the map
  var facts = [
    "<span class='" + (s.ended_well ? "ok" : "bad") + "' id='track-outcome'>" +
      esc(s.outcome) + "</span>",
    "<span>flown <b id='track-duration'>" + fmt(s.duration_s, 1) + "</b> s</span>",
    "<span><b id='track-reached'>" + s.reached.length + "</b> of " + s.items +
      " items reached" + (s.reached.length ? " (seq " + s.reached[0] + "\u2026" +
      s.reached[s.reached.length - 1] + ")" : "") + "</span>",
    "<span>lowest AGL en route <b><span id='track-lowest-agl' data-value='" +
      (s.lowest_agl_m === null ? "" : String(s.lowest_agl_m)) + "'>" +
      fmt(s.lowest_agl_m, 2) + "</span> m</b>" + (s.lowest_at ? " at " +
      s.lowest_at[0].toFixed(5) + ", " + s.lowest_at[1].toFixed(5) : "") + "</span>",
    "<span>lowest of the whole track <b id='track-lowest-all'>" +
      fmt(s.track_lowest_agl_m, 1) + "</b> m</span>",
    "<span>farthest from the plan <b><span id='track-deviation' data-value='" +
      (s.max_deviation_m === null ? "" : String(s.max_deviation_m)) + "'>" +
      fmt(s.max_deviation_m, 1) + "</span> m</b></span>",
    "<span>" + n + " positions</span>"
  ];
  var box = document.createElement("section");
  box.id = "track-summary";
  box.innerHTML = "<b>flown track</b> " + facts.join(" ");
  var mapDiv = document.getElementById("map");
  mapDiv.parentNode.insertBefore(box, mapDiv);
  g.map.invalidateSize();

  var legend = L.control({ position: "bottomleft" });
  legend.onAdd = function () {
    var div = L.DomUtil.create("div", "legend track-legend");
    var rows = ["<div><b>flown, m above our DEM</b></div>"];
    t.bands.slice().reverse().forEach(function (b) {
      var label = b.from === null ? "below " + b.to : b.to === null ? b.from + " and more"
        : b.from + " \u2013 " + b.to;
      rows.push("<div><i style='background:" + b.colour + "'></i>" + label + "</div>");
    });
    rows.push("<div><i style='background:" + t.no_dem_colour + "'></i>off our DEM</div>");
    rows.push("<div>required clearance " + t.required_m + " m</div>");
    div.innerHTML = rows.join("");
    return div;
  };
  legend.addTo(g.map);
  document.body.dataset.trackRuns = String(runs);
  document.body.dataset.trackReady = "1";
})();
