/* The map page's script (gcs_planner.mapview): draws the data embedded in #map-data with
   the inlined Leaflet, and the clearance profile as an inline SVG. Loads nothing. */
(function () {
  "use strict";
  var data = JSON.parse(document.getElementById("map-data").textContent);
  var STATUS_COLOURS = { "OK": "#2e7d32", "VERTICAL": "#2e7d32", "LOW": "#c62828",
    "BELOW GROUND": "#c62828", "NO DATA": "#757575" };

  function fmt(value, digits) {
    return value === null || value === undefined ? "-" : value.toFixed(digits);
  }
  function esc(text) {
    return String(text).replace(/[&<>"]/g, function (c) {
      return { "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" }[c];
    });
  }

  var map = L.map("map", { attributionControl: !!data.tiles, zoomSnap: 0.25 });
  var bounds = L.latLngBounds([]);
  var layers = {};
  if (data.base) {
    layers["DEM hillshade (" + data.dem + ")"] =
      L.imageOverlay(data.base.uri, data.base.bounds, { className: "dem-base" }).addTo(map);
  }
  if (data.tiles) {
    var tiles = L.tileLayer(data.tiles, { attribution: "tiles: " + esc(data.tiles_host),
      maxZoom: 19 });
    if (!data.base) { tiles.addTo(map); }
    map.attributionControl.setPrefix("Leaflet");
    L.control.layers(null, { "online tiles": tiles }, { collapsed: false }).addTo(map);
  }
  L.control.scale({ imperial: false, maxWidth: 160 }).addTo(map);

  // the flown legs, coloured by their verdict; a DO_JUMP's way back dashed
  var legLines = [];
  data.legs.forEach(function (leg) {
    if (!leg.start || !leg.end) { return; }
    var line = L.polyline([leg.start, leg.end], {
      color: STATUS_COLOURS[leg.status] || "#1565c0", weight: 4, opacity: 0.9,
      dashArray: leg.kind === "jump" ? "8 6" : null, className: "leg-line"
    }).addTo(map);
    line.bindTooltip(leg.kind + " leg " + leg.leg + " (seq " + leg.from + "\u2192" + leg.to +
      "): lowest " + fmt(leg.clearance, 2) + " m, " + leg.status, { sticky: true });
    line.on("mousemove", function (e) { hoverNear(leg.leg, e.latlng); });
    line.on("mouseout", unhover);
    legLines.push(line);
    bounds.extend(line.getBounds());
  });
  if (!legLines.length && data.path.length > 1) {  // no DEM: the track alone
    var track = L.polyline(data.path, { color: "#1565c0", weight: 3, className: "leg-line" });
    track.addTo(map);
    bounds.extend(track.getBounds());
  }

  function icon(text, extra) {
    return L.divIcon({ className: "wp-icon" + (extra ? " " + extra : ""), html: esc(text),
      iconSize: [18, 18] });
  }
  if (data.home) {
    L.marker([data.home.lat, data.home.lon], { icon: icon("H", "home"), title: "home" })
      .bindPopup("<b>home</b><br>" + fmt(data.home.amsl, 1) + " m AMSL").addTo(map);
    bounds.extend([data.home.lat, data.home.lon]);
  }
  data.items.forEach(function (item) {
    if (item.lat === null || item.lon === null) { return; }
    var rows = [["command", item.name + " (" + item.command + ")"],
      ["frame", item.frame_name + " (" + item.frame + ")"],
      ["altitude AMSL", fmt(item.amsl, 1) + " m"], ["altitude AGL", fmt(item.agl, 1) + " m"],
      ["clearance of the leg to it", fmt(item.clearance, 2) + " m"]];
    var html = "<b>item " + item.seq + "</b><table class='popup-table'>" +
      rows.map(function (r) { return "<tr><td>" + esc(r[0]) + "</td><td>" + esc(r[1]) +
        "</td></tr>"; }).join("") + "</table>";
    L.marker([item.lat, item.lon], { icon: icon(item.seq), title: "item " + item.seq,
      riseOnHover: true }).bindPopup(html).addTo(map);
    bounds.extend([item.lat, item.lon]);
  });
  data.zones.forEach(function (zone) {
    var out = zone.keep === "out";
    var style = out ? { color: "#c62828", weight: 2, fillColor: "#ef5350", fillOpacity: 0.25 }
      : { color: "#1565c0", weight: 2, dashArray: "6 4", fill: false };
    style.className = "zone zone-" + zone.keep;
    var shape = zone.circle
      ? L.circle([zone.circle.lat, zone.circle.lon], L.extend({ radius: zone.circle.radius_m },
        style))
      : L.polygon(zone.polygon, style);
    var heights = (zone.floor === null ? "ground" : zone.floor + " m") + " to " +
      (zone.ceiling === null ? "no ceiling" : zone.ceiling + " m") + " " + zone.alt_ref;
    shape.bindTooltip((out ? "keep out: " : "keep in: ") + esc(zone.name) + " (" + heights +
      ")", { sticky: true }).addTo(map);
    bounds.extend(zone.circle ? L.latLng(zone.circle.lat, zone.circle.lon)
      .toBounds(2 * zone.circle.radius_m) : shape.getBounds());  // a circle's needs a view
  });
  data.rally.forEach(function (r, i) {
    L.marker([r.lat, r.lon], { icon: icon("R" + (i + 1), "rally"), title: "rally point" })
      .bindPopup("<b>rally point " + (i + 1) + "</b><br>" + fmt(r.alt_m, 1) + " m " +
        (r.relative ? "above home" : "AMSL")).addTo(map);
    bounds.extend([r.lat, r.lon]);
  });
  if (data.lowest) {
    var low = data.lowest;
    L.marker([low.lat, low.lon], { icon: L.divIcon({ className: "low-icon", html: "\u25BC",
      iconSize: [16, 22] }), title: "lowest clearance", zIndexOffset: 1000 })
      .bindPopup("<b>lowest clearance " + document.getElementById("lowest-clearance")
        .textContent + " m</b><br>leg " + low.leg + " (seq " + low.from + "\u2192" + low.to +
        ")<br>" + low.lat.toFixed(6) + ", " + low.lon.toFixed(6)).addTo(map);
  }
  if (bounds.isValid()) {
    map.fitBounds(bounds.pad(0.05));
  } else if (data.base) {
    map.fitBounds(data.base.bounds);
  } else {
    map.setView([0, 0], 2);
  }

  // the legend
  var legend = L.control({ position: "bottomright" });
  legend.onAdd = function () {
    var div = L.DomUtil.create("div", "legend");
    var rows = ["<div><i style='background:#2e7d32'></i>leg keeps " + data.required_m +
      " m</div>", "<div><i style='background:#c62828'></i>leg below it</div>",
      "<div><i style='background:#757575'></i>leg without DEM data</div>",
      "<div><span style='color:#c62828'>\u25BC</span> lowest clearance</div>"];
    if (data.zones.length) {
      rows.push("<div><i style='background:#ef5350'></i>keep-out zone</div>");
      rows.push("<div><i style='border-top:2px dashed #1565c0;height:0'></i>keep-in zone</div>");
    }
    if (data.rally.length) {
      rows.push("<div><i class='dot' style='background:#6a1b9a'></i>rally point</div>");
    }
    if (data.base && data.base.low !== null) {
      rows.push("<div>ground height, m AMSL</div><div class='ramp' style='background:" +
        "linear-gradient(to right," + data.base.ramp.join(",") + ")'></div>" +
        "<div class='ends'><span>" + data.base.low.toFixed(0) + "</span><span>" +
        data.base.high.toFixed(0) + "</span></div>");
    }
    div.innerHTML = rows.join("");
    return div;
  };
  legend.addTo(map);

  // the clearance profile under the map, linked to the map both ways
  var prof = data.profile;
  var box = document.getElementById("profile");
  var W = Math.max(box.clientWidth - 20, 300), H = Math.max(box.clientHeight - 4, 120);
  var M = { l: 52, r: 12, t: 10, b: 24 };
  var finite = prof.c.filter(function (v) { return v !== null; });
  var highlight = L.circleMarker([0, 0], { radius: 7, color: "#ff6f00", weight: 3,
    fill: false, interactive: false, className: "highlight" });
  var cursor = null, dot = null, readout = null;
  var xOf = null, yOf = null;
  if (!finite.length) {
    box.innerHTML = "<svg viewBox='0 0 " + W + " " + H + "'><text class='none' x='" + M.l +
      "' y='" + (H / 2) + "'>no clearance profile: " +
      (data.dem ? "no leg with ground data" : "no DEM given") + "</text></svg>";
  } else {
    var dMax = Math.max(prof.d[prof.d.length - 1], 1);
    var cMin = Math.min(0, Math.min.apply(null, finite));
    var cMax = Math.max(data.required_m * 1.2, Math.max.apply(null, finite)) * 1.05;
    xOf = function (d) { return M.l + (W - M.l - M.r) * d / dMax; };
    yOf = function (c) { return M.t + (H - M.t - M.b) * (cMax - c) / (cMax - cMin); };
    var parts = [], run = [];
    prof.d.forEach(function (d, i) {
      if (prof.c[i] === null) { if (run.length) { parts.push(run); } run = []; return; }
      run.push(xOf(d).toFixed(1) + "," + yOf(prof.c[i]).toFixed(1));
    });
    if (run.length) { parts.push(run); }
    var svg = ["<svg viewBox='0 0 " + W + " " + H + "' preserveAspectRatio='none'>"];
    svg.push("<line class='axis' x1='" + M.l + "' y1='" + yOf(cMin) + "' x2='" + (W - M.r) +
      "' y2='" + yOf(cMin) + "'/>");
    svg.push("<line class='axis' x1='" + M.l + "' y1='" + M.t + "' x2='" + M.l + "' y2='" +
      (H - M.b) + "'/>");
    niceTicks(cMin, cMax, 5).forEach(function (v) {
      svg.push("<text class='tick' text-anchor='end' x='" + (M.l - 4) + "' y='" +
        (yOf(v) + 4) + "'>" + v + "</text>");
    });
    niceTicks(0, dMax / 1000, 8).forEach(function (v) {
      svg.push("<text class='tick' text-anchor='middle' x='" + xOf(v * 1000) + "' y='" +
        (H - 8) + "'>" + v + (v === 0 ? " km" : "") + "</text>");
    });
    svg.push("<line class='ground' x1='" + M.l + "' y1='" + yOf(0) + "' x2='" + (W - M.r) +
      "' y2='" + yOf(0) + "'/>");
    svg.push("<line class='required' x1='" + M.l + "' y1='" + yOf(data.required_m) +
      "' x2='" + (W - M.r) + "' y2='" + yOf(data.required_m) + "'/>");
    parts.forEach(function (p) {
      svg.push("<polyline class='line' points='" + p.join(" ") + "'/>");
    });
    if (data.lowest) {
      var li = lowestSample();
      if (li >= 0) {
        svg.push("<circle class='lowest' r='5' cx='" + xOf(prof.d[li]) + "' cy='" +
          yOf(prof.c[li]) + "'/>");
      }
    }
    svg.push("<line class='cursor' visibility='hidden' y1='" + M.t + "' y2='" + (H - M.b) +
      "'/><circle class='dot' r='4' visibility='hidden'/>" +
      "<text class='readout' x='" + (M.l + 8) + "' y='" + (M.t + 12) + "'></text></svg>");
    box.innerHTML = svg.join("");
    var el = box.querySelector("svg");
    cursor = el.querySelector(".cursor");
    dot = el.querySelector(".dot");
    readout = el.querySelector(".readout");
    el.addEventListener("mousemove", function (e) {
      var rect = el.getBoundingClientRect();
      var x = (e.clientX - rect.left) * W / rect.width;
      var d = (x - M.l) / (W - M.l - M.r) * dMax;
      show(nearestByDistance(d));
    });
    el.addEventListener("mouseleave", unhover);
  }

  function niceTicks(lo, hi, count) {
    var span = hi - lo;
    if (!(span > 0)) { return [lo]; }
    var step = Math.pow(10, Math.floor(Math.log10(span / count)));
    [1, 2, 5, 10].some(function (m) {
      if (span / (step * m) <= count) { step *= m; return true; } return false;
    });
    var out = [];
    for (var v = Math.ceil(lo / step) * step; v <= hi + 1e-9; v += step) {
      out.push(Math.round(v * 1000) / 1000);
    }
    return out;
  }
  function lowestSample() {
    var best = -1;
    prof.c.forEach(function (c, i) {
      if (prof.leg[i] === data.lowest.leg && c !== null &&
          (best < 0 || c < prof.c[best])) { best = i; }
    });
    return best;
  }
  function nearestByDistance(d) {
    var lo = 0, hi = prof.d.length - 1;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (prof.d[mid] < d) { lo = mid; } else { hi = mid; }
    }
    return Math.abs(prof.d[lo] - d) <= Math.abs(prof.d[hi] - d) ? lo : hi;
  }
  function hoverNear(legIndex, latlng) {
    var best = -1, bestD = Infinity;
    prof.leg.forEach(function (n, i) {
      if (n !== legIndex) { return; }
      var dl = prof.lat[i] - latlng.lat, dn = prof.lon[i] - latlng.lng;
      var dd = dl * dl + dn * dn;
      if (dd < bestD) { bestD = dd; best = i; }
    });
    if (best >= 0) { show(best); }
  }
  function show(i) {
    if (i < 0 || i >= prof.d.length) { return; }
    highlight.setLatLng([prof.lat[i], prof.lon[i]]);
    if (!map.hasLayer(highlight)) { highlight.addTo(map); }
    if (!cursor) { return; }
    var x = xOf(prof.d[i]);
    cursor.setAttribute("x1", x); cursor.setAttribute("x2", x);
    cursor.setAttribute("visibility", "visible");
    if (prof.c[i] !== null) {
      dot.setAttribute("cx", x); dot.setAttribute("cy", yOf(prof.c[i]));
      dot.setAttribute("visibility", "visible");
    }
    readout.textContent = (prof.d[i] / 1000).toFixed(2) + " km, leg " + prof.leg[i] +
      ": clearance " + fmt(prof.c[i], 1) + " m";
    box.dataset.hover = String(i);
  }
  function unhover() {
    if (map.hasLayer(highlight)) { map.removeLayer(highlight); }
    if (cursor) {
      cursor.setAttribute("visibility", "hidden"); dot.setAttribute("visibility", "hidden");
      readout.textContent = "";
    }
    delete box.dataset.hover;
  }
  window.gcsMap = { map: map, data: data, show: show, unhover: unhover };
  document.body.dataset.ready = "1";
})();
