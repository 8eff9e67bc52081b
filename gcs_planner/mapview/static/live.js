/* The live layer of the map page (gcs_planner.mapview.live): the vehicle's marker, pointing
   along its heading, its trail and a readout (position, altitude AMSL and above our DEM,
   mode, armed, the mission item in flight), moved by the server's events (/events, same
   origin). Loads nothing else. */
(function () {
  "use strict";
  var g = window.gcsMap;
  var cfg = JSON.parse(document.getElementById("extra-live").textContent);
  var style = document.createElement("style");
  style.textContent = ".live-icon { width: 26px; height: 26px; margin-left: -13px !important;" +
    " margin-top: -13px !important; }" +
    ".live-icon div { width: 26px; height: 26px; line-height: 26px; text-align: center;" +
    " font-size: 22px; color: #ff6f00; text-shadow: 0 0 3px #000; }" +
    ".live-readout { background: rgba(38, 50, 56, 0.9); color: #eceff1; padding: 6px 9px;" +
    " border-radius: 4px; min-width: 210px; font-variant-numeric: tabular-nums; }" +
    ".live-readout b { color: #fff; } .live-readout .armed { color: #ff8a80; }" +
    ".live-readout .state { color: #b0bec5; font-size: 11px; }";
  document.head.appendChild(style);

  var fmt = g.fmt;
  function set(id, text) { document.getElementById(id).textContent = text; }

  var readout = L.control({ position: "topright" });
  readout.onAdd = function () {
    var div = L.DomUtil.create("div", "live-readout");
    div.id = "live-readout";
    div.innerHTML = "<div><b>live</b> <span class='state' id='live-status'>waiting for the " +
      "vehicle</span></div>" +
      "<div>position <b id='live-pos'>-</b></div>" +
      "<div>altitude <b id='live-amsl'>-</b> m AMSL, <b id='live-agl'>-</b> m above " +
      "our DEM</div>" +
      "<div>heading <b id='live-heading'>-</b>\u00b0</div>" +
      "<div>mode <b id='live-mode'>-</b>, <b id='live-armed'>-</b></div>" +
      "<div>mission item <b id='live-item'>-</b></div>";
    L.DomEvent.disableClickPropagation(div);
    return div;
  };
  readout.addTo(g.map);

  var trail = L.polyline([], { color: "#ff6f00", weight: 3, opacity: 0.85,
    className: "live-trail" }).addTo(g.map);
  var marker = null;
  var arrow = null;
  var updates = 0;
  var MAX_TRAIL = 20000;

  function update(s) {
    updates += 1;
    document.body.dataset.liveUpdates = String(updates);
    set("live-mode", s.mode || "-");
    var armed = document.getElementById("live-armed");
    armed.textContent = s.armed ? "ARMED" : "disarmed";
    armed.className = s.armed ? "armed" : "";
    set("live-item", s.item === null || s.item === undefined ? "-" : String(s.item));
    if (s.lat === null || s.lat === undefined) {
      set("live-status", "no position yet");
      return;
    }
    var at = [s.lat, s.lon];
    set("live-status", "t " + fmt(s.t, 1) + " s since boot");
    set("live-pos", s.lat.toFixed(6) + ", " + s.lon.toFixed(6));
    set("live-amsl", fmt(s.alt_amsl, 1));
    set("live-agl", fmt(s.agl, 1));
    set("live-heading", fmt(s.heading, 0));
    if (marker === null) {
      marker = L.marker(at, { icon: L.divIcon({ className: "live-icon",
        html: "<div>\u27a4</div>", iconSize: [26, 26] }), title: "vehicle",
        zIndexOffset: 2000, interactive: false }).addTo(g.map);
      arrow = marker.getElement().firstChild;
      if (!g.data.path.length && !g.data.base) { g.map.setView(at, 15); }
    } else {
      marker.setLatLng(at);
    }
    // the glyph points east: turn it to the heading (degrees from north)
    arrow.style.transform = "rotate(" + ((s.heading === null ? 90 : s.heading) - 90) + "deg)";
    var last = trail.getLatLngs();
    if (!last.length || last[last.length - 1].lat !== s.lat ||
        last[last.length - 1].lng !== s.lon) {
      trail.addLatLng(at);
      if (last.length > MAX_TRAIL) { trail.setLatLngs(last.slice(-MAX_TRAIL)); }
    }
    document.body.dataset.liveTrail = String(trail.getLatLngs().length);
    var box = document.getElementById("live-readout");
    box.dataset.lat = String(s.lat);
    box.dataset.lon = String(s.lon);
  }

  var source = new EventSource(cfg.events);
  var ended = false;
  source.onmessage = function (e) { update(JSON.parse(e.data)); };
  source.addEventListener("end", function () {
    // the server closes the stream after this: let it, then stop the reconnection that
    // would follow (within the 1 s retry), so the stream is neither aborted nor re-asked
    ended = true;
    set("live-status", "the flight is over: no more updates");
    setTimeout(function () {
      source.close();
      document.body.dataset.liveEnded = "1";
    }, 500);
  });
  source.onerror = function () {
    if (ended) { return; }
    if (source.readyState === EventSource.CLOSED) {
      set("live-status", "the server stopped");
    } else {
      set("live-status", "reconnecting to the server");
    }
  };
  document.body.dataset.liveReady = "1";
})();
