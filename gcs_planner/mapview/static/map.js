/* The map page's script (gcs_planner.mapview): draws the data embedded in #map-data with
   the inlined Leaflet, and the clearance profile as an inline SVG. Loads nothing.
   One vehicle's page is the data itself; a fleet's has data.vehicles (each the same shape)
   and data.fleet: every vehicle in its colour, a time slider moving each along the timed
   path the separation check flies it on, and each pair's closest approach. */
(function () {
  "use strict";
  var data = JSON.parse(document.getElementById("map-data").textContent);
  var fleet = data.fleet || null;
  var vehicles = data.vehicles || [data];
  var multi = !!data.vehicles;
  if (multi) {  // a layer drawn over any page (gcsMap.data.path) finds every vehicle's track
    data.path = [].concat.apply([], vehicles.map(function (v) { return v.path; }));
  }
  var STATUS_COLOURS = { "OK": "#2e7d32", "VERTICAL": "#2e7d32", "LOW": "#c62828",
    "BELOW GROUND": "#c62828", "NO DATA": "#757575" };
  var KEPT = { "OK": true, "VERTICAL": true };
  var PAIR_COLOUR = "#d81b60";

  function fmt(value, digits) {
    return value === null || value === undefined ? "-" : value.toFixed(digits);
  }
  function esc(text) {
    return String(text).replace(/[&<>"']/g, function (c) {
      return { "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" }[c];
    });
  }
  function label(v) { return multi ? esc(v.name) + ": " : ""; }

  var map = L.map("map", { attributionControl: !!data.tiles, zoomSnap: 0.25 });
  var bounds = L.latLngBounds([]);
  if (data.base) {
    map.createPane("base").style.zIndex = 250;  // over tiles, under every drawn layer
    L.imageOverlay(data.base.uri, data.base.bounds, { className: "dem-base", pane: "base" })
      .addTo(map);
  }
  if (data.tiles) {
    var tiles = L.tileLayer(data.tiles, { attribution: "tiles: " + esc(data.tiles_host),
      maxZoom: 19 });
    if (!data.base) { tiles.addTo(map); }
    map.attributionControl.setPrefix("Leaflet");
    L.control.layers(null, { "online tiles": tiles }, { collapsed: false }).addTo(map);
  }
  L.control.scale({ imperial: false, maxWidth: 160 }).addTo(map);

  function icon(text, extra) {
    var side = multi && !/takeoff|landing|home|rally/.test(extra || "") ? 13 : 18;
    return L.divIcon({ className: "wp-icon" + (extra ? " " + extra : ""), html: esc(text),
      iconSize: [side, side] });
  }
  // a fleet vehicle's markers ringed in its colour (class vehicle-K), its lowest in it
  if (multi) {
    var style = document.createElement("style");
    style.textContent = vehicles.map(function (v, k) {
      return ".wp-icon.vehicle-" + k + " { border-color: " + v.colour + "; } " +
        ".low-icon.vehicle-" + k + " { color: " + v.colour + "; }";
    }).join("\n");
    document.head.appendChild(style);
  }
  function own(k) { return multi ? " vehicle-" + k : ""; }

  // one vehicle: its legs (coloured by verdict; a fleet's kept legs in the vehicle's colour),
  // items, home, takeoff, landing, loiter circles and lowest clearance
  function drawVehicle(v, k) {
    var colour = v.colour || "#1565c0";
    var legLines = [];
    v.legs.forEach(function (leg) {
      if (!leg.start || !leg.end) { return; }
      var stroke = multi && KEPT[leg.status] ? colour : STATUS_COLOURS[leg.status] || colour;
      var line = L.polyline([leg.start, leg.end], {
        color: stroke, weight: 4, opacity: 0.9, dashArray: leg.kind === "jump" ? "8 6" : null,
        className: "leg-line" + (multi ? " vehicle-" + k : "")
      }).addTo(map);
      line.bindTooltip(label(v) + leg.kind + " leg " + leg.leg + " (seq " + leg.from +
        "\u2192" + leg.to + "): lowest " + fmt(leg.clearance, 2) + " m, " + leg.status,
        { sticky: true });
      line.on("mousemove", function (e) { hoverNear(leg.leg, e.latlng, k); });
      line.on("mouseout", unhover);
      legLines.push(line);
      bounds.extend(line.getBounds());
    });
    if (!legLines.length && v.path.length > 1) {  // no DEM: the track alone
      var track = L.polyline(v.path, { color: colour, weight: 3,
        className: "leg-line" + (multi ? " vehicle-" + k : "") });
      track.addTo(map);
      bounds.extend(track.getBounds());
    }
    if (v.home) {
      L.marker([v.home.lat, v.home.lon], { icon: icon("H", "home" + own(k)),
        title: (multi ? v.name + " " : "") + "home" })
        .bindPopup("<b>" + label(v) + "home</b><br>" + fmt(v.home.amsl, 1) + " m AMSL")
        .addTo(map);
      bounds.extend([v.home.lat, v.home.lon]);
    }
    v.items.forEach(function (item) {
      if (item.lat === null || item.lon === null) { return; }
      var rows = [["command", item.name + " (" + item.command + ")"],
        ["frame", item.frame_name + " (" + item.frame + ")"],
        ["altitude AMSL", fmt(item.amsl, 1) + " m"], ["altitude AGL", fmt(item.agl, 1) + " m"],
        ["clearance of the leg to it", fmt(item.clearance, 2) + " m"]];
      var html = "<b>" + label(v) + "item " + item.seq + "</b><table class='popup-table'>" +
        rows.map(function (r) { return "<tr><td>" + esc(r[0]) + "</td><td>" + esc(r[1]) +
          "</td></tr>"; }).join("") + "</table>";
      L.marker([item.lat, item.lon], { icon: icon(item.seq, own(k).trim()), title:
        (multi ? v.name + " " : "") + "item " + item.seq, riseOnHover: true })
        .bindPopup(html).addTo(map);
      bounds.extend([item.lat, item.lon]);
    });
    drawGeometry(v, colour, k);
    if (v.lowest) {
      var low = v.lowest;
      var shown = multi ? fmt(low.clearance_m, 2) : document.getElementById(
        "lowest-clearance").textContent;
      L.marker([low.lat, low.lon], { icon: L.divIcon({ className: "low-icon" + own(k),
        html: "\u25BC", iconSize: [16, 22] }), title: label(v) + "lowest clearance",
        zIndexOffset: 1000 })
        .bindPopup("<b>" + label(v) + "lowest clearance " + shown + " m</b><br>leg " +
          low.leg + " (seq " + low.from + "\u2192" + low.to + ")<br>" + low.lat.toFixed(6) +
          ", " + low.lon.toFixed(6)).addTo(map);
    }
  }

  function drawGeometry(v, colour, k) {
    var geo = v.geometry;
    if (!geo) { return; }
    geo.loiters.forEach(function (c) {
      var text = label(v) + c.name + " (item " + c.seq + ")" + (c.radius_m > 0
        ? ", radius " + fmt(c.radius_m, 0) + " m" : ", over the point");
      var shape = c.radius_m > 0
        ? L.circle([c.lat, c.lon], { radius: c.radius_m, color: colour, weight: 2,
          dashArray: "4 4", fill: false, className: "loiter-circle" })
        : L.circleMarker([c.lat, c.lon], { radius: 9, color: colour, weight: 2,
          dashArray: "3 3", fill: false, className: "loiter-circle" });
      shape.bindTooltip(text, { sticky: true }).addTo(map);
    });
    if (geo.takeoff) {
      L.marker([geo.takeoff.lat, geo.takeoff.lon], { icon: icon("\u2191", "takeoff" +
        own(k)), title: label(v) + "takeoff", zIndexOffset: 500 })
        .bindPopup("<b>" + label(v) + "takeoff</b> (item " + geo.takeoff.seq + ")")
        .addTo(map);
    }
    if (geo.landing) {
      var land = geo.landing;
      if (land.approach) {
        L.polyline(land.approach, { color: "#263238", weight: 3, dashArray: "10 5",
          className: "approach-line" }).bindTooltip(label(v) + "landing approach (from " +
          "DO_LAND_START's waypoint to the touchdown)", { sticky: true }).addTo(map);
      }
      L.marker([land.lat, land.lon], { icon: icon("\u2193", "landing" + own(k)),
        title: label(v) + "landing", zIndexOffset: 500 })
        .bindPopup("<b>" + label(v) + "landing</b> (" + esc(land.name) + ", item " +
          land.seq + ")").addTo(map);
    }
  }

  vehicles.forEach(drawVehicle);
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
  if (bounds.isValid()) {
    map.fitBounds(bounds.pad(0.05));
  } else if (data.base) {
    map.fitBounds(data.base.bounds);
  } else {
    map.setView([0, 0], 2);
  }

  // the legend
  function has(what) {
    return vehicles.some(function (v) { return v.geometry && what(v.geometry); });
  }
  var legend = L.control({ position: "bottomright" });
  legend.onAdd = function () {
    var div = L.DomUtil.create("div", "legend");
    var rows = [];
    if (multi) {
      vehicles.forEach(function (v) {
        rows.push("<div><i style='background:" + v.colour + "'></i>" + esc(v.name) + "</div>");
      });
      rows.push("<div><i style='border-top:2px dashed " + PAIR_COLOUR + ";height:0'></i>" +
        "closest approach of a pair</div>");
    } else {
      rows.push("<div><i style='background:#2e7d32'></i>leg keeps " + data.required_m +
        " m</div>");
    }
    rows.push("<div><i style='background:#c62828'></i>leg below the required clearance" +
      "</div>", "<div><i style='background:#757575'></i>leg without DEM data</div>",
      "<div><span style='color:#c62828'>\u25BC</span> lowest clearance</div>");
    if (has(function (g) { return g.takeoff; })) {
      rows.push("<div><span class='key takeoff'>\u2191</span> takeoff</div>");
    }
    if (has(function (g) { return g.landing; })) {
      rows.push("<div><span class='key landing'>\u2193</span> landing</div>");
    }
    if (has(function (g) { return g.landing && g.landing.approach; })) {
      rows.push("<div><i style='border-top:3px dashed #263238;height:0'></i>landing " +
        "approach</div>");
    }
    if (has(function (g) { return g.loiters.length; })) {
      rows.push("<div><i class='ring'></i>loiter circle at its radius</div>");
    }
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

  // the clearance profile under the map (one line a vehicle), linked to the map both ways
  var box = document.getElementById("profile");
  var W = Math.max(box.clientWidth - 20, 300), H = Math.max(box.clientHeight - 4, 120);
  var M = { l: 52, r: 12, t: 10, b: 24 };
  var finite = [], dMax = 1;
  vehicles.forEach(function (v) {
    v.profile.c.forEach(function (c) { if (c !== null) { finite.push(c); } });
    if (v.profile.d.length) { dMax = Math.max(dMax, v.profile.d[v.profile.d.length - 1]); }
  });
  var highlight = L.circleMarker([0, 0], { radius: 7, color: "#ff6f00", weight: 3,
    fill: false, interactive: false, className: "highlight" });
  var cursor = null, dot = null, readout = null;
  var xOf = null, yOf = null;
  if (!finite.length) {
    box.innerHTML = "<svg viewBox='0 0 " + W + " " + H + "'><text class='none' x='" + M.l +
      "' y='" + (H / 2) + "'>no clearance profile: " +
      (data.dem ? "no leg with ground data" : "no DEM given") + "</text></svg>";
  } else {
    var required = vehicles.map(function (v) { return v.required_m; });
    var cMin = Math.min(0, Math.min.apply(null, finite));
    var cMax = Math.max(Math.max.apply(null, required) * 1.2,
      Math.max.apply(null, finite)) * 1.05;
    xOf = function (d) { return M.l + (W - M.l - M.r) * d / dMax; };
    yOf = function (c) { return M.t + (H - M.t - M.b) * (cMax - c) / (cMax - cMin); };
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
    required.filter(function (r, i) { return required.indexOf(r) === i; }).forEach(
      function (r) {
        svg.push("<line class='required' x1='" + M.l + "' y1='" + yOf(r) + "' x2='" +
          (W - M.r) + "' y2='" + yOf(r) + "'/>");
      });
    vehicles.forEach(function (v, k) {
      var prof = v.profile, parts = [], run = [];
      prof.d.forEach(function (d, i) {
        if (prof.c[i] === null) { if (run.length) { parts.push(run); } run = []; return; }
        run.push(xOf(d).toFixed(1) + "," + yOf(prof.c[i]).toFixed(1));
      });
      if (run.length) { parts.push(run); }
      var style = multi ? " style='stroke:" + v.colour + "'" : "";
      parts.forEach(function (p) {
        svg.push("<polyline class='line' data-vehicle='" + k + "'" + style + " points='" +
          p.join(" ") + "'/>");
      });
      if (v.lowest) {
        var li = lowestSample(v);
        if (li >= 0) {
          svg.push("<circle class='lowest' r='5' cx='" + xOf(prof.d[li]) + "' cy='" +
            yOf(prof.c[li]) + "'/>");
        }
      }
    });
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
      var y = (e.clientY - rect.top) * H / rect.height;
      var d = (x - M.l) / (W - M.l - M.r) * dMax;
      var best = null;  // the vehicle whose line runs nearest the pointer there
      vehicles.forEach(function (v, k) {
        var prof = v.profile;
        if (!prof.d.length || d > prof.d[prof.d.length - 1] + dMax * 0.01) { return; }
        var i = nearestByDistance(prof, d);
        var gap = prof.c[i] === null ? Infinity : Math.abs(yOf(prof.c[i]) - y);
        if (best === null || gap < best.gap) { best = { i: i, k: k, gap: gap }; }
      });
      if (best) { show(best.i, best.k); } else { unhover(); }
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
  function lowestSample(v) {
    var best = -1, prof = v.profile;
    prof.c.forEach(function (c, i) {
      if (prof.leg[i] === v.lowest.leg && c !== null &&
          (best < 0 || c < prof.c[best])) { best = i; }
    });
    return best;
  }
  function nearestByDistance(prof, d) {
    var lo = 0, hi = prof.d.length - 1;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (prof.d[mid] < d) { lo = mid; } else { hi = mid; }
    }
    return Math.abs(prof.d[lo] - d) <= Math.abs(prof.d[hi] - d) ? lo : hi;
  }
  function hoverNear(legIndex, latlng, k) {
    var prof = vehicles[k].profile, best = -1, bestD = Infinity;
    prof.leg.forEach(function (n, i) {
      if (n !== legIndex) { return; }
      var dl = prof.lat[i] - latlng.lat, dn = prof.lon[i] - latlng.lng;
      var dd = dl * dl + dn * dn;
      if (dd < bestD) { bestD = dd; best = i; }
    });
    if (best >= 0) { show(best, k); }
  }
  // sample i of vehicle k's profile (k: 0, the only one of a single vehicle's page)
  function show(i, k) {
    k = k || 0;
    var v = vehicles[k], prof = v ? v.profile : null;
    if (!prof || i < 0 || i >= prof.d.length) { return; }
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
    readout.textContent = (multi ? v.name + " " : "") + (prof.d[i] / 1000).toFixed(2) +
      " km, leg " + prof.leg[i] + ": clearance " + fmt(prof.c[i], 1) + " m";
    box.dataset.hover = String(i);
    if (multi) { box.dataset.vehicle = String(k); }
  }
  function unhover() {
    if (map.hasLayer(highlight)) { map.removeLayer(highlight); }
    if (cursor) {
      cursor.setAttribute("visibility", "hidden"); dot.setAttribute("visibility", "hidden");
      readout.textContent = "";
    }
    delete box.dataset.hover;
    delete box.dataset.vehicle;
  }

  // a fleet: the time slider, each vehicle where the separation check has it, the pairs
  var gcsMap = { map: map, data: data, show: show, unhover: unhover, vehicles: vehicles,
    fmt: fmt, esc: esc };  // fmt and esc for the extra layers (track.js, live.js)
  if (fleet) { drawFleet(gcsMap); }

  function drawFleet(api) {
    var slider = document.getElementById("time-slider");
    var readoutT = document.getElementById("time-readout");
    var play = document.getElementById("play");
    var end = Math.max(fleet.end_s, 1);
    slider.max = String(end);
    map.createPane("fleet").style.zIndex = 650;  // above the item markers, below popups
    var markers = vehicles.map(function (v) {
      return L.circleMarker([v.timed.lat[0], v.timed.lon[0]], { radius: 8, color: "#fff",
        weight: 2, fillColor: v.colour, fillOpacity: 1, className: "vehicle-marker",
        pane: "fleet" })
        .bindTooltip(esc(v.name), { permanent: true, direction: "right", offset: [8, 0],
          className: "vehicle-label" }).addTo(map);
    });
    var rows = document.querySelectorAll("#vehicles tr.vehicle");
    function at(v, t) {  // [lat, lon, alt, state] on the timed path, linear between vertices
      var T = v.timed.t, n = T.length - 1;
      if (t <= T[0]) { return [v.timed.lat[0], v.timed.lon[0], v.timed.alt[0], "on the pad"]; }
      if (t >= T[n]) {
        return [v.timed.lat[n], v.timed.lon[n], v.timed.alt[n],
          v.ends_airborne ? "holding" : "landed"];
      }
      var lo = 0, hi = n;
      while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (T[mid] <= t) { lo = mid; } else { hi = mid; } }
      var u = (t - T[lo]) / (T[hi] - T[lo]);
      function mix(a) { return a[lo] + u * (a[hi] - a[lo]); }
      return [mix(v.timed.lat), mix(v.timed.lon), mix(v.timed.alt), "flying"];
    }
    function setTime(t) {
      t = Math.min(Math.max(Number(t), 0), end);
      slider.value = String(t);
      vehicles.forEach(function (v, k) {
        var p = at(v, t);
        markers[k].setLatLng([p[0], p[1]]);
        if (rows[k]) {
          rows[k].querySelector(".where").textContent = p[3] + ", " + p[2].toFixed(0) +
            " m AMSL";
        }
      });
      readoutT.textContent = t.toFixed(0) + " s of " + end.toFixed(0) + " s";
      document.body.dataset.time = String(t);
    }
    slider.addEventListener("input", function () { setTime(slider.value); });
    var playing = null;
    function stop() {
      if (playing !== null) { cancelAnimationFrame(playing); playing = null; }
      play.textContent = "\u25B6";
    }
    play.addEventListener("click", function () {
      if (playing !== null) { stop(); return; }
      if (Number(slider.value) >= end) { setTime(0); }
      var last = null;
      play.textContent = "\u275A\u275A";
      function frame(now) {
        if (last !== null) { setTime(Number(slider.value) + (now - last) / 1000 * end / 40); }
        last = now;
        if (Number(slider.value) >= end) { stop(); return; }
        playing = requestAnimationFrame(frame);
      }
      playing = requestAnimationFrame(frame);
    });
    var pairRows = document.querySelectorAll("#pairs tr.pair");
    fleet.pairs.forEach(function (p, k) {
      if (!p.a_at) { return; }
      var line = L.polyline([[p.a_at[0], p.a_at[1]], [p.b_at[0], p.b_at[1]]], {
        color: PAIR_COLOUR, weight: 3, dashArray: "6 4", className: "pair-line",
        pane: "fleet" }).addTo(map);
      [p.a_at, p.b_at].forEach(function (q) {
        L.circleMarker([q[0], q[1]], { radius: 4, color: PAIR_COLOUR, weight: 2,
          fillColor: "#fff", fillOpacity: 1, className: "pair-end", interactive: false,
          pane: "fleet" })
          .addTo(map);
      });
      var text = esc(p.a) + "\u2013" + esc(p.b) + ": closest " + p.horizontal_m.toFixed(1) +
        " m apart at " + p.at_s.toFixed(0) + " s, " + p.vertical_m.toFixed(1) +
        " m height difference";
      line.bindTooltip(text, { sticky: true });
      function jump() {
        stop();
        setTime(p.at_s);
        pairRows.forEach(function (r) { r.classList.remove("chosen"); });
        if (pairRows[k]) { pairRows[k].classList.add("chosen"); }
        map.panTo(line.getCenter(), { animate: false });
      }
      line.on("click", jump);
      if (pairRows[k]) { pairRows[k].addEventListener("click", jump); }
    });
    setTime(0);
    api.setTime = setTime;
    api.markers = markers;
    api.at = at;
  }

  window.gcsMap = gcsMap;
  document.body.dataset.ready = "1";
})();
