/* motionkit 3-D replay: draws a scene description (problems/view.py: scene_payload) with the
 * vendored three.js bundle (window.MKTHREE, three_bundle.min.js) and replays its motions.
 *
 * Units and frames: metres, the robot's base frame, z up. Poses arrive as base64 float32 rows
 * of 3x4 transforms; every body's pose at every frame is given (the kinematics was done in
 * Python), so the page only interpolates between frames: positions linearly, rotations by
 * slerp; "solution" motions (IK sets) hold each frame instead.
 *
 * Page state for tests and scripts, written as data-* attributes: on <body> data-webgl,
 * data-viewers-ready, data-errors (set by the page's error hook), data-resources (number of
 * resources the page fetched: always 0 for a self-contained file); on each viewer element
 * data-time, data-frame (frame of its first motion), data-playing, data-renders.
 * URL hash: #t=SECONDS or #frame=N starts paused there; #paused starts paused at 0.
 */
(function () {
  "use strict";
  var T = window.MKTHREE;
  var ROBOT_ROUGHNESS = 0.5, OBSTACLE_COLOR = 0x8796a8, GHOST_OPACITY = 0.22;
  var MARGIN_PX = 300;  // a report's viewer exists while within this distance of the screen

  function bytes(b64) {
    var bin = atob(b64), out = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out.buffer;
  }
  function f32(b64) { return new Float32Array(bytes(b64)); }
  function u32(b64) { return new Uint32Array(bytes(b64)); }

  /* a 4x4 from 12 numbers (row-major top three rows), array a at offset o */
  function mat12(a, o) {
    o = o || 0;
    var m = new T.Matrix4();
    m.set(a[o], a[o + 1], a[o + 2], a[o + 3], a[o + 4], a[o + 5], a[o + 6], a[o + 7],
          a[o + 8], a[o + 9], a[o + 10], a[o + 11], 0, 0, 0, 1);
    return m;
  }

  function hashParams() {
    var out = {};
    String(window.location.hash || "").replace(/^#/, "").split("&").forEach(function (kv) {
      if (!kv) return;
      var p = kv.split("=");
      out[decodeURIComponent(p[0])] = p.length > 1 ? decodeURIComponent(p[1]) : "";
    });
    return out;
  }

  /* ---- geometry ------------------------------------------------------------------------- */

  function shapeGeometry(s, meshes) {
    var g;
    if (s.type === "box") return new T.BoxGeometry(s.size[0], s.size[1], s.size[2]);
    if (s.type === "sphere") return new T.SphereGeometry(s.radius, 32, 16);
    if (s.type === "cylinder") {
      g = new T.CylinderGeometry(s.radius, s.radius, s.length, 32);
      return g.rotateX(Math.PI / 2);  // three.js cylinders run along y, FCL's along z
    }
    if (s.type === "capsule") {
      g = new T.CapsuleGeometry(s.radius, s.length, 8, 24);
      return g.rotateX(Math.PI / 2);
    }
    if (s.type === "mesh") {
      var m = meshes[s.mesh];
      if (!m) throw new Error("mesh " + s.mesh + " missing from the mesh table");
      g = new T.BufferGeometry();
      g.setAttribute("position", new T.BufferAttribute(f32(m.vertices), 3));
      g.setIndex(new T.BufferAttribute(u32(m.faces), 1));
      g.computeVertexNormals();
      return g;
    }
    if (s.type === "prism") {
      var shape = new T.Shape(s.outline.map(function (p) { return new T.Vector2(p[0], p[1]); }));
      s.holes.forEach(function (h) {
        shape.holes.push(new T.Path(h.map(function (p) { return new T.Vector2(p[0], p[1]); })));
      });
      g = new T.ExtrudeGeometry(shape, { depth: Math.max(s.z1 - s.z0, 1e-4), bevelEnabled: false });
      return g.translate(0, 0, s.z0);
    }
    throw new Error("unknown shape type " + s.type);
  }

  /* ---- one motion: decomposed poses and its robot instance -------------------------------- */

  function Motion(spec, robot, viewer) {
    this.spec = spec;
    this.times = f32(spec.times);
    var rows = f32(spec.poses), F = spec.frames, B = robot.bodies.length;
    this.F = F; this.B = B;
    this.pos = new Float32Array(F * B * 3);
    this.quat = new Float32Array(F * B * 4);
    var p = new T.Vector3(), q = new T.Quaternion(), sc = new T.Vector3();
    for (var k = 0; k < F * B; k++) {
      mat12(rows, 12 * k).decompose(p, q, sc);
      p.toArray(this.pos, 3 * k);
      q.toArray(this.quat, 4 * k);
    }
    var material = new T.MeshStandardMaterial({
      color: new T.Color(spec.color), roughness: ROBOT_ROUGHNESS, metalness: 0.05,
      transparent: spec.ghost, opacity: spec.ghost ? GHOST_OPACITY : 1, depthWrite: !spec.ghost,
    });
    viewer.track(material);
    this.group = new T.Group();
    this.bodies = robot.bodies.map(function (body) {
      var g = new T.Group();
      g.matrixAutoUpdate = false;
      body.parts.forEach(function (part) {
        var mesh = new T.Mesh(viewer.geometry(part.shape), material);
        mesh.matrixAutoUpdate = false;
        mesh.matrix.copy(mat12(part.offset));
        g.add(mesh);
      });
      this.group.add(g);
      return g;
    }, this);
    if (spec.trace) {
      var line = new T.BufferGeometry();
      line.setAttribute("position", new T.BufferAttribute(f32(spec.trace), 3));
      viewer.track(line);
      var lm = new T.LineBasicMaterial({ color: new T.Color(spec.color), transparent: spec.ghost, opacity: 0.8 });
      viewer.track(lm);
      this.group.add(new T.Line(line, lm));
    }
    this.frame = 0;
  }

  /* index i with times[i] <= t (0 before the start, F-1 after the end) */
  Motion.prototype.index = function (t) {
    var lo = 0, hi = this.F - 1, ts = this.times;
    if (t >= ts[hi]) return hi;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid; else hi = mid;
    }
    return lo;
  };

  Motion.prototype.setTime = function (t) {
    var i = this.index(t), j = Math.min(i + 1, this.F - 1), a = 0;
    if (j > i && this.spec.time_unit !== "solution") {
      a = Math.min(1, Math.max(0, (t - this.times[i]) / (this.times[j] - this.times[i])));
    }
    this.frame = a > 0.5 ? j : i;
    var p0 = new T.Vector3(), p1 = new T.Vector3(), q0 = new T.Quaternion(), q1 = new T.Quaternion();
    var one = new T.Vector3(1, 1, 1);
    for (var b = 0; b < this.B; b++) {
      var ki = i * this.B + b, kj = j * this.B + b;
      p0.fromArray(this.pos, 3 * ki); p1.fromArray(this.pos, 3 * kj);
      q0.fromArray(this.quat, 4 * ki); q1.fromArray(this.quat, 4 * kj);
      p0.lerp(p1, a); q0.slerp(q1, a);
      this.bodies[b].matrix.compose(p0, q0, one);
      this.bodies[b].matrixWorldNeedsUpdate = true;
    }
  };

  /* ---- the viewer -------------------------------------------------------------------------- */

  function el(tag, cls, text) {
    var e = document.createElement(tag);
    if (cls) e.className = cls;
    if (text !== undefined) e.textContent = text;
    return e;
  }

  function niceStep(x) {
    var p = Math.pow(10, Math.floor(Math.log10(x))), m = x / p;
    return p * (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10);
  }

  function Viewer(root, data, meshes) {
    this.root = root;
    this.data = data;
    this.meshes = meshes;
    this.disposables = [];
    this.geometries = {};
    this.renders = 0;
    this.playing = false;
    this.t = 0;
    this.speed = 1;
    this.buildDom();
    this.renderer = new T.WebGLRenderer({ antialias: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.canvasBox.appendChild(this.renderer.domElement);
    this.scene = new T.Scene();
    this.scene.background = new T.Color(0xf3f5f8);
    this.addLights();
    this.addObstacles();
    this.motions = data.motions.map(function (m) {
      var motion = new Motion(m, data.robots[m.robot], this);
      this.scene.add(motion.group);
      return motion;
    }, this);
    this.addMarkers();
    this.addRegion();
    this.duration = this.timeline();
    if (this.unit === "solution") this.slider.max = Math.max(Math.round(this.duration) - 1, 0);
    this.buildLegend();
    this.frameCamera();
    this.resize();
    var self = this;
    this.onResize = function () { self.resize(); self.render(); };
    window.addEventListener("resize", this.onResize);
  }

  Viewer.prototype.track = function (x) { this.disposables.push(x); return x; };

  Viewer.prototype.geometry = function (shape) {
    var key = JSON.stringify(shape);
    if (!this.geometries[key]) this.geometries[key] = this.track(shapeGeometry(shape, this.meshes));
    return this.geometries[key];
  };

  Viewer.prototype.buildDom = function () {
    var r = this.root, self = this;
    r.classList.add("mk-viewer");
    this.canvasBox = el("div", "mk-canvas");
    var bar = el("div", "mk-bar");
    this.button = el("button", "mk-play", "play");
    this.button.type = "button";
    this.button.addEventListener("click", function () { self.playing ? self.pause() : self.play(); });
    this.slider = el("input", "mk-slider");
    this.slider.type = "range"; this.slider.min = 0; this.slider.max = 1000; this.slider.value = 0;
    this.slider.addEventListener("input", function () {
      self.pause();
      self.setTime(self.sliderTime(Number(self.slider.value)));
    });
    this.label = el("span", "mk-time");
    this.speedBox = el("select", "mk-speed");
    [0.25, 0.5, 1, 2].forEach(function (s) {
      var o = el("option", "", s + "×"); o.value = s; if (s === 1) o.selected = true;
      self.speedBox.appendChild(o);
    });
    this.speedBox.addEventListener("change", function () { self.speed = Number(self.speedBox.value); });
    var reset = el("button", "mk-reset", "reset view");
    reset.type = "button";
    reset.addEventListener("click", function () { self.controls.reset(); self.render(); });
    bar.appendChild(this.button); bar.appendChild(this.slider); bar.appendChild(this.label);
    bar.appendChild(this.speedBox); bar.appendChild(reset);
    // keys, once the viewer has focus (a click on it): space plays/pauses, arrows step
    r.tabIndex = 0;
    r.addEventListener("keydown", function (e) {
      if (e.target !== r && e.target.tagName !== "CANVAS") return;
      if (e.key === " ") { self.playing ? self.pause() : self.play(); e.preventDefault(); }
      if (e.key === "ArrowRight" || e.key === "ArrowLeft") {
        self.pause();
        var step = self.unit === "solution" ? 1 : self.duration / 100;
        self.setTime(self.t + (e.key === "ArrowRight" ? step : -step));
        e.preventDefault();
      }
    });
    this.legend = el("div", "mk-legend");
    r.appendChild(this.canvasBox); r.appendChild(bar); r.appendChild(this.legend);
    (this.data.notes || []).forEach(function (n) { r.appendChild(el("div", "mk-note", n)); });
  };

  Viewer.prototype.addLights = function () {
    this.scene.add(new T.HemisphereLight(0xffffff, 0x8a939e, 1.6));
    var sun = new T.DirectionalLight(0xffffff, 2.2);
    sun.position.set(2, -3, 5);
    this.scene.add(sun);
    var fill = new T.DirectionalLight(0xffffff, 0.6);
    fill.position.set(-3, 2, 1);
    this.scene.add(fill);
  };

  Viewer.prototype.addObstacles = function () {
    var mat = this.track(new T.MeshStandardMaterial({
      color: OBSTACLE_COLOR, roughness: 0.85, metalness: 0, transparent: true, opacity: 0.7,
    }));
    var edges = this.track(new T.LineBasicMaterial({ color: 0x4a5868, transparent: true, opacity: 0.55 }));
    this.obstacles = new T.Group();
    this.data.obstacles.forEach(function (o) {
      var g = this.geometry(o.shape);
      var mesh = new T.Mesh(g, mat);
      mesh.matrixAutoUpdate = false;
      mesh.matrix.copy(mat12(o.pose));
      if (o.shape.type !== "mesh") {
        mesh.add(new T.LineSegments(this.track(new T.EdgesGeometry(g, 25)), edges));
      }
      mesh.name = o.name;
      this.obstacles.add(mesh);
    }, this);
    this.scene.add(this.obstacles);
  };

  Viewer.prototype.addMarkers = function () {
    this.data.markers.forEach(function (k) {
      var axes = new T.AxesHelper(k.size);
      axes.matrixAutoUpdate = false;
      axes.matrix.copy(mat12(k.pose));
      axes.material.depthTest = false;  // a target inside the robot stays visible
      axes.renderOrder = 10;
      this.track(axes.geometry); this.track(axes.material);
      this.scene.add(axes);
    }, this);
  };

  /* a map's bounds: a rectangle on the floor */
  Viewer.prototype.addRegion = function () {
    var r = this.data.region;
    if (!r) return;
    var z = this.data.floor_z || 0, pts = [r[0], r[1], z, r[2], r[1], z, r[2], r[3], z, r[0], r[3], z, r[0], r[1], z];
    var g = this.track(new T.BufferGeometry());
    g.setAttribute("position", new T.BufferAttribute(new Float32Array(pts), 3));
    this.scene.add(new T.Line(g, this.track(new T.LineBasicMaterial({ color: 0x333a44 }))));
  };

  /* replay length: the longest motion; solution sets hold their last frame one second */
  Viewer.prototype.timeline = function () {
    var end = 0, solutions = this.motions.length > 0;
    this.motions.forEach(function (m) {
      if (m.spec.ghost) return;
      end = Math.max(end, m.times[m.F - 1]);
      if (m.spec.time_unit !== "solution") solutions = false;
    });
    this.unit = solutions ? "solution" : this.motions.some(function (m) {
      return !m.spec.ghost && m.spec.time_unit === "s";
    }) ? "s" : "path";
    return end + (solutions ? 1 : 0);
  };

  Viewer.prototype.buildLegend = function () {
    var groups = [], self = this;
    this.motions.forEach(function (m) {
      if (groups.indexOf(m.spec.group) < 0) groups.push(m.spec.group);
    });
    groups.forEach(function (name) {
      var members = self.motions.filter(function (m) { return m.spec.group === name; });
      var item = el("label", "mk-item");
      var box = el("input"); box.type = "checkbox"; box.checked = true;
      box.addEventListener("change", function () {
        members.forEach(function (m) { m.group.visible = box.checked; });
        self.render();
      });
      var swatch = el("span", "mk-swatch"); swatch.style.background = members[0].spec.color;
      item.appendChild(box); item.appendChild(swatch); item.appendChild(document.createTextNode(name));
      var notes = members.map(function (m) { return m.spec.note; }).filter(Boolean);
      if (notes.length) item.appendChild(el("span", "mk-item-note", " " + notes.join("; ")));
      self.legend.appendChild(item);
    });
    if (this.data.obstacles.length) {
      var item = el("label", "mk-item"), box = el("input");
      box.type = "checkbox"; box.checked = true;
      box.addEventListener("change", function () { self.obstacles.visible = box.checked; self.render(); });
      var swatch = el("span", "mk-swatch"); swatch.style.background = "#8796a8";
      item.appendChild(box); item.appendChild(swatch);
      item.appendChild(document.createTextNode("obstacles (" + this.data.obstacles.length + ")"));
      this.legend.appendChild(item);
    }
  };

  /* camera and floor from the extents of everything drawn, at the start and at the end */
  Viewer.prototype.frameCamera = function () {
    var box = new T.Box3(), self = this;
    // the bodies' matrices are set by hand (matrixAutoUpdate off): refresh the world matrices
    this.setTime(this.duration);
    this.scene.updateMatrixWorld(true);
    box.expandByObject(this.scene);
    this.setTime(0);
    this.scene.updateMatrixWorld(true);
    box.expandByObject(this.scene);
    if (box.isEmpty()) box.set(new T.Vector3(-1, -1, 0), new T.Vector3(1, 1, 1));
    var c = box.getCenter(new T.Vector3()), size = box.getSize(new T.Vector3());
    var radius = Math.max(0.5 * size.length(), 0.05);
    var floorZ = this.data.floor_z;
    if (floorZ !== null && floorZ !== undefined) {
      floorZ = Math.min(floorZ, box.min.z);
      var step = niceStep(Math.max(size.x, size.y, 0.1) / 8);
      var n = 2 * Math.ceil((0.75 * Math.max(size.x, size.y) + step) / step);
      var grid = new T.GridHelper(n * step, n, 0xa9b3bf, 0xd3d9e0);
      grid.rotation.x = Math.PI / 2;  // GridHelper lies in x-z; the scene is z up
      grid.position.set(Math.round(c.x / step) * step, Math.round(c.y / step) * step, floorZ - 1e-3);
      this.track(grid.geometry); this.track(grid.material);
      this.scene.add(grid);
    }
    this.camera = new T.PerspectiveCamera(38, 1, radius / 100, radius * 100);
    this.camera.up.set(0, 0, 1);
    var dir = this.data.camera === "top" ? new T.Vector3(0, -0.35, 1) : new T.Vector3(1.25, -1.0, 0.75);
    var dist = radius / Math.sin(19 * Math.PI / 180) * 0.78;  // 38° vertical field of view
    this.camera.position.copy(c).addScaledVector(dir.normalize(), dist);
    this.camera.lookAt(c);
    this.controls = new T.OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.copy(c);
    this.controls.update();
    this.controls.saveState();  // what "reset view" returns to
    this.controls.addEventListener("change", function () { self.render(); });
  };

  Viewer.prototype.resize = function () {
    var w = Math.max(this.canvasBox.clientWidth, 100), h = Math.max(this.canvasBox.clientHeight, 100);
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  };

  Viewer.prototype.setTime = function (t) {
    this.t = Math.min(Math.max(t, 0), this.duration);
    this.motions.forEach(function (m) { m.setTime(this.t); }, this);
    if (!this.slider) return;
    this.slider.value = this.unit === "solution" ? Math.round(this.t)
      : this.duration > 0 ? Math.round(1000 * this.t / this.duration) : 0;
    var first = this.motions.filter(function (m) { return !m.spec.ghost; })[0] || this.motions[0];
    if (this.unit === "solution") {
      this.label.textContent = first ? "solution " + (first.frame + 1) + " / " + first.F : "";
    } else {
      this.label.textContent = this.unit === "s" ? "t = " + this.t.toFixed(2) + " s"
        : "untimed path, " + Math.round(100 * this.t / Math.max(this.duration, 1e-9)) + " %";
    }
    this.root.setAttribute("data-time", this.t.toFixed(4));
    this.root.setAttribute("data-frame", first ? String(first.frame) : "0");
    if (this.camera) this.render();
  };

  /* the slider steps through the solutions of an IK set, else through 1000 steps of the replay */
  Viewer.prototype.sliderTime = function (value) {
    return this.unit === "solution" ? value : this.duration * value / 1000;
  };

  Viewer.prototype.render = function () {
    if (!this.renderer) return;
    this.renderer.render(this.scene, this.camera);
    this.renders++;
    this.root.setAttribute("data-renders", String(this.renders));
  };

  Viewer.prototype.play = function () {
    if (this.playing || this.duration <= 0) return;
    var self = this, last = null;
    this.playing = true;
    this.button.textContent = "pause";
    this.root.setAttribute("data-playing", "1");
    if (this.t >= this.duration) this.setTime(0);
    function step(now) {
      if (!self.playing) return;
      if (last !== null) {
        var t = self.t + self.speed * Math.min(now - last, 100) / 1000;
        self.setTime(t > self.duration ? 0 : t);
      }
      last = now;
      self.raf = window.requestAnimationFrame(step);
    }
    this.raf = window.requestAnimationFrame(step);
  };

  Viewer.prototype.pause = function () {
    this.playing = false;
    if (this.raf) window.cancelAnimationFrame(this.raf);
    this.button.textContent = "play";
    this.root.setAttribute("data-playing", "0");
  };

  Viewer.prototype.dispose = function () {
    this.pause();
    window.removeEventListener("resize", this.onResize);
    this.controls.dispose();
    this.disposables.forEach(function (d) { d.dispose(); });
    this.renderer.dispose();
    this.renderer.forceContextLoss();
    this.root.textContent = "";
    this.root.classList.remove("mk-viewer");
  };

  /* ---- mounting ------------------------------------------------------------------------------ */

  function sceneOf(root) {
    var src = document.getElementById(root.getAttribute("data-scene"));
    var data = JSON.parse(src.textContent);
    var table = document.getElementById("mk-meshes");
    var meshes = data.meshes || (table ? JSON.parse(table.textContent) : {});
    return { data: data, meshes: meshes };
  }

  function mount(root, options) {
    var s = sceneOf(root);
    var v = new Viewer(root, s.data, s.meshes);
    var h = hashParams();
    if (h.t !== undefined) v.setTime(Number(h.t));
    else if (h.frame !== undefined && v.motions.length) {
      var m = v.motions[0];
      v.setTime(m.times[Math.min(Math.max(parseInt(h.frame, 10) || 0, 0), m.F - 1)]);
    } else v.setTime(0);
    if (h.t === undefined && h.frame === undefined && h.paused === undefined && options.autoplay) v.play();
    else v.pause();
    document.body.setAttribute("data-viewers-ready", String(
      Number(document.body.getAttribute("data-viewers-ready") || 0) + 1));
    return v;
  }

  function webglVersion() {
    var c = document.createElement("canvas");
    if (c.getContext("webgl2")) return "webgl2";
    return c.getContext("webgl") ? "webgl" : "none";
  }

  /* every .mk-view element; in a page with several (a report) each viewer exists only while
   * it is near the screen, so the browser's limit on WebGL contexts is never reached */
  function mountAll() {
    var roots = Array.prototype.slice.call(document.querySelectorAll(".mk-view"));
    var gl = webglVersion();
    document.body.setAttribute("data-webgl", gl);
    if (gl === "none") {
      roots.forEach(function (r) { r.appendChild(el("div", "mk-note", "3-D replay: WebGL is not available")); });
      return;
    }
    var lazy = roots.length > 1 && "IntersectionObserver" in window;
    if (!lazy) { roots.forEach(function (r) { r.mkViewer = mount(r, { autoplay: true }); }); return; }
    // the ones on screen now, at once (the observer's first report comes a frame later)
    roots.forEach(function (r) {
      var box = r.getBoundingClientRect();
      if (box.top < window.innerHeight + MARGIN_PX && box.bottom > -MARGIN_PX) r.mkViewer = mount(r, { autoplay: true });
    });
    var io = new IntersectionObserver(function (entries) {
      entries.forEach(function (e) {
        var r = e.target;
        if (e.isIntersecting && !r.mkViewer) r.mkViewer = mount(r, { autoplay: true });
        else if (!e.isIntersecting && r.mkViewer) { r.mkViewer.dispose(); r.mkViewer = null; }
      });
    }, { rootMargin: MARGIN_PX + "px" });
    roots.forEach(function (r) { io.observe(r); });
  }

  function reportResources() {
    var n = performance.getEntriesByType("resource").length;
    document.body.setAttribute("data-resources", String(n));
  }

  window.MotionKitViewer = { mountAll: mountAll, Viewer: Viewer };
  function start() {
    mountAll();
    reportResources();
    window.addEventListener("load", reportResources);
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start);
  else start();
})();
