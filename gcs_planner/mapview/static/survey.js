/* A survey on the map page (gcs_planner.mapview.survey): its area, each line's camera-on
   stretch, every photo and its footprint, drawn after map.js from data.survey. A survey
   holds thousands of photos, so each kind is ONE layer (one SVG path of many subpaths),
   in a pane under the legs and items (the photos over the legs), with no tooltip per
   photo; the layer control toggles each. Sets body[data-survey=1] when drawn. */
(function () {
  "use strict";
  var api = window.gcsMap, survey = api && api.data.survey;
  if (!survey) { return; }
  var map = api.map;
  var COLOURS = { area: "#263238", line: "#ff6f00", footprint: "#00897b", photo: "#ffffff" };
  map.createPane("survey").style.zIndex = 390;  // under the overlay pane (legs, zones)
  map.createPane("survey-photos").style.zIndex = 450;  // over the legs, under the markers

  var footprints = L.polygon(survey.footprints.map(function (f) {
    return [[[f[0], f[1]], [f[2], f[3]], [f[4], f[5]], [f[6], f[7]]]];
  }), { pane: "survey", color: COLOURS.footprint, weight: 0.7, opacity: 0.55,
    fillColor: COLOURS.footprint, fillOpacity: 0.12, fillRule: "nonzero",
    interactive: false, className: "survey-footprints" });
  var area = L.polygon(survey.area, { pane: "survey", color: COLOURS.area, weight: 2.5,
    dashArray: "8 5", fill: false, className: "survey-area" });
  area.bindTooltip("survey " + survey.kind + ": " +
    (survey.figures.area_m2 / 1e4).toFixed(1) + " ha", { sticky: true });
  var lines = L.polyline(survey.lines, { pane: "survey", color: COLOURS.line, weight: 10,
    opacity: 0.5, lineCap: "butt", interactive: false, className: "survey-lines" });
  var p = survey.photos;  // a zero-length subpath with round caps: a dot (SVG 1.1, 11.4)
  var photos = L.polyline(p.lat.map(function (lat, i) {
    return [[lat, p.lon[i]], [lat, p.lon[i]]];
  }), { pane: "survey-photos", color: COLOURS.photo, weight: 5, opacity: 1, lineCap: "round",
    interactive: false, className: "survey-photos" });
  [footprints, area, lines, photos].forEach(function (layer) { layer.addTo(map); });

  // everything the photos cover in view (the legs' bounds leave out the footprints' edges)
  var all = footprints.getBounds().extend(area.getBounds());
  if (all.isValid() && !map.getBounds().contains(all)) {
    map.fitBounds(map.getBounds().extend(all), { animate: false });
  }

  function key(style, text) { return "<i class='survey-key' style='" + style + "'></i>" + text; }
  var overlays = {};
  overlays[key("border-top:2px dashed " + COLOURS.area, "survey area")] = area;
  overlays[key("background:" + COLOURS.line + ";opacity:0.6;height:8px",
    "survey line (camera on)")] = lines;
  overlays[key("border:1px solid " + COLOURS.footprint + ";background:rgba(0,137,123,0.15);" +
    "height:10px", "photo footprints (" + survey.figures.photos + ")")] = footprints;
  overlays[key("background:" + COLOURS.photo + ";border:1px solid #263238;" +
    "border-radius:50%;width:8px;height:8px",
    "photos")] = photos;
  L.control.layers(null, overlays, { collapsed: false, position: "topright" }).addTo(map);

  api.survey = { area: area, lines: lines, footprints: footprints, photos: photos };
  document.body.dataset.survey = "1";
})();
