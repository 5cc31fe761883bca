/* dissect manual: the interactive 3D views of manual.html.
 *
 * Reads the JSON of <script id="dissect-scene"> (dissect.manual.model3d:
 * every form's pieces as voxel boxes, each step's moving piece and path,
 * voxel units, +z up) and turns each <figure data-view="..."> into a live
 * view: drag (or one finger sideways) turns it, the wheel (after a click into
 * the view) or two fingers zoom, right-drag pans; a vertical swipe scrolls
 * the page. A step's view shows the pieces in place muted, the moving piece
 * in its colour, sliding along its path again and again, with an arrow for
 * the way it travels; a cover view
 * explodes its form, the pieces moving apart from its centre and back, with
 * a slider. The picture stays in the figure: it is what prints, what
 * "Picture" shows, and all there is where WebGL or three.js is missing.
 *
 * One WebGL context draws every view (browsers allow only a few): each view
 * is a 2D canvas, and the views on screen are drawn by the shared renderer
 * and copied into their canvas when something moved. Classic script (no
 * modules: browsers do not load modules from file://); needs
 * viewer/three.min.js and viewer/OrbitControls.js (three.js 0.147.0) first.
 *
 * The page's state is on <html data-viewer="...">: "ready" (with
 * data-viewer-views, the number of live views), "off" (no WebGL or no
 * three.js; data-viewer-detail says which) or "error".
 */
(function () {
  "use strict";

  var root = document.documentElement;
  var MOVE_S = 1.4, HOLD_START_S = 0.7, HOLD_END_S = 1.0; // a step's loop
  var EXPLODE_S = 1.3, EXPLODE_HOLD_S = 1.2; // the cover's loop
  var FOV = 30, MAX_DPR = 2, MARGIN = 1.08;

  function state(s, detail) {
    root.setAttribute("data-viewer", s);
    if (detail) root.setAttribute("data-viewer-detail", detail);
  }

  var dataEl = document.getElementById("dissect-scene");
  if (!dataEl) return;
  if (typeof THREE === "undefined" || !THREE.OrbitControls) {
    state("off", "three.js did not load (viewer/three.min.js, viewer/OrbitControls.js)");
    return;
  }
  var data = JSON.parse(dataEl.textContent);

  // ------------------------------------------------------------ renderer
  var glCanvas = document.createElement("canvas");
  var attrs = { antialias: true, alpha: false, depth: true, stencil: false };
  var gl = null;
  try {
    gl = glCanvas.getContext("webgl2", attrs) || glCanvas.getContext("webgl", attrs);
  } catch (e) {
    gl = null;
  }
  if (!gl) {
    state("off", "no WebGL in this browser: the pictures stay");
    return;
  }
  var renderer = new THREE.WebGLRenderer({ canvas: glCanvas, context: gl, antialias: true });
  renderer.setPixelRatio(1);
  renderer.setClearColor(0xffffff, 1);
  var glW = 0, glH = 0;

  // ------------------------------------------------------------ geometry
  var DIRS = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]];

  // the four corners of the face of unit cube (x, y, z) on side d, counter-clockwise seen from outside
  function faceCorners(x, y, z, d) {
    var a = DIRS[d], ax = d >> 1, s = a[ax] > 0 ? 1 : 0;
    var u = (ax + 1) % 3, v = (ax + 2) % 3, out = [];
    var uv = a[ax] > 0 ? [[0, 0], [1, 0], [1, 1], [0, 1]] : [[0, 0], [0, 1], [1, 1], [1, 0]];
    for (var i = 0; i < 4; i++) {
      var p = [x, y, z];
      p[ax] += s;
      p[u] += uv[i][0];
      p[v] += uv[i][1];
      out.push(p);
    }
    return out;
  }

  // a piece's boxes -> its exposed unit faces (mesh) and their outlines (lines), as in the pictures
  function pieceGeometry(boxes) {
    var cells = {}, list = [], i, x, y, z;
    for (i = 0; i < boxes.length; i++) {
      var b = boxes[i];
      for (x = b[0]; x < b[3]; x++)
        for (y = b[1]; y < b[4]; y++)
          for (z = b[2]; z < b[5]; z++) {
            cells[x + "," + y + "," + z] = true;
            list.push([x, y, z]);
          }
    }
    var pos = [], nrm = [], idx = [], line = [], lo = [1e9, 1e9, 1e9], hi = [-1e9, -1e9, -1e9];
    for (i = 0; i < list.length; i++) {
      var c = list[i];
      for (var k = 0; k < 3; k++) {
        lo[k] = Math.min(lo[k], c[k]);
        hi[k] = Math.max(hi[k], c[k] + 1);
      }
      for (var d = 0; d < 6; d++) {
        var n = DIRS[d];
        if (cells[c[0] + n[0] + "," + (c[1] + n[1]) + "," + (c[2] + n[2])]) continue;
        var q = faceCorners(c[0], c[1], c[2], d), base = pos.length / 3;
        for (var j = 0; j < 4; j++) {
          pos.push(q[j][0], q[j][1], q[j][2]);
          nrm.push(n[0], n[1], n[2]);
          var r = q[(j + 1) % 4];
          line.push(q[j][0], q[j][1], q[j][2], r[0], r[1], r[2]);
        }
        idx.push(base, base + 1, base + 2, base, base + 2, base + 3);
      }
    }
    var mesh = new THREE.BufferGeometry();
    mesh.setAttribute("position", new THREE.Float32BufferAttribute(pos, 3));
    mesh.setAttribute("normal", new THREE.Float32BufferAttribute(nrm, 3));
    mesh.setIndex(idx);
    var edges = new THREE.BufferGeometry();
    edges.setAttribute("position", new THREE.Float32BufferAttribute(line, 3));
    var centre = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
    return { mesh: mesh, edges: edges, lo: lo, hi: hi, centre: centre };
  }

  var geometries = {}; // "form/piece" -> pieceGeometry, shared by the views
  function geometry(form, pid) {
    var key = form + "/" + pid;
    if (!geometries[key]) {
      var pieces = data.forms[form].pieces;
      for (var i = 0; i < pieces.length; i++)
        if (pieces[i].id === pid) geometries[key] = pieceGeometry(pieces[i].boxes);
    }
    return geometries[key];
  }

  var materials = {};
  function material(hex) {
    if (!materials[hex]) {
      var face = new THREE.MeshLambertMaterial({ color: new THREE.Color(hex) });
      face.polygonOffset = true; // the outlines draw over the faces
      face.polygonOffsetFactor = 1;
      face.polygonOffsetUnits = 1;
      var edge = new THREE.LineBasicMaterial({ color: new THREE.Color(hex).multiplyScalar(0.5) });
      materials[hex] = { face: face, edge: edge };
    }
    return materials[hex];
  }

  function pieceObject(form, pid, hex) {
    var g = geometry(form, pid), m = material(hex), group = new THREE.Group();
    group.add(new THREE.Mesh(g.mesh, m.face));
    group.add(new THREE.LineSegments(g.edges, m.edge));
    return group;
  }

  function addLights(scene) {
    scene.add(new THREE.AmbientLight(0xffffff, 0.55));
    var key = new THREE.DirectionalLight(0xffffff, 0.6);
    key.position.set(0.35, -0.55, 0.75); // the pictures' light
    scene.add(key);
    var fill = new THREE.DirectionalLight(0xffffff, 0.18);
    fill.position.set(-0.4, 0.6, -0.3);
    scene.add(fill);
  }

  // the way the piece travels: a dark shaft and cone (solid, as lines are one pixel wide in
  // WebGL), drawn over the pieces so the part inside the form shows too
  function arrowObject(from, dir, len) {
    var mat = new THREE.MeshBasicMaterial({ color: 0x111111, depthTest: false, transparent: true, opacity: 0.8 });
    var head = Math.min(1.4, len * 0.3), group = new THREE.Group();
    var shaft = new THREE.Mesh(new THREE.CylinderGeometry(0.09, 0.09, len - head, 12), mat);
    shaft.position.y = (len - head) / 2;
    var cone = new THREE.Mesh(new THREE.ConeGeometry(head * 0.38, head, 20), mat);
    cone.position.y = len - head / 2;
    group.add(shaft, cone);
    group.position.copy(from);
    group.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), dir); // the cylinder's axis is +y
    group.traverse(function (o) {
      o.renderOrder = 10;
    });
    return group;
  }

  // ------------------------------------------------------------ views
  function vec(a) {
    return new THREE.Vector3(a[0], a[1], a[2]);
  }

  function ease(t) {
    return t < 0.5 ? 2 * t * t : 1 - 2 * (1 - t) * (1 - t);
  }

  // the least camera distance at which `box` fits the frame, looking along fwd at the target
  function fitDistance(view, box, fwd, right, up) {
    var tanY = Math.tan(((FOV / 2) * Math.PI) / 180), tanX = tanY / view.aspect;
    var dist = 1e-3, c = new THREE.Vector3();
    for (var i = 0; i < 8; i++) {
      c.set(i & 1 ? box.max.x : box.min.x, i & 2 ? box.max.y : box.min.y, i & 4 ? box.max.z : box.min.z);
      c.sub(view.target);
      var depth = c.dot(fwd); // along the line of sight, beyond the target
      dist = Math.max(dist, Math.abs(c.dot(right)) / tanX - depth, Math.abs(c.dot(up)) / tanY - depth);
    }
    return dist * MARGIN;
  }

  // the pictures' camera (dissect.render.draw.Camera): azimuth 0 looks along +y, degrees. The
  // distance is the least at which the view's box fits the frame (a step's: the form and the
  // piece along its whole path), plus a margin; a cover's view has two boxes, the form and the
  // explosion at its widest, and its distance follows the explosion (cameraDistance).
  function placeCamera(view) {
    var az = (view.cam.azimuth * Math.PI) / 180, el = (view.cam.elevation * Math.PI) / 180;
    var fwd = new THREE.Vector3(Math.sin(az) * Math.cos(el), Math.cos(az) * Math.cos(el), -Math.sin(el));
    var right = new THREE.Vector3().crossVectors(fwd, new THREE.Vector3(0, 0, 1)).normalize();
    var up = new THREE.Vector3().crossVectors(right, fwd);
    view.near = fitDistance(view, view.box, fwd, right, up);
    view.far = view.wideBox ? fitDistance(view, view.wideBox, fwd, right, up) : view.near;
    view.zoom = 1;
    var dist = cameraDistance(view);
    view.camera.up.set(0, 0, 1);
    view.camera.position.copy(view.target).addScaledVector(fwd, -dist);
    view.camera.near = view.near / 50;
    view.camera.far = view.far * 8;
    view.camera.lookAt(view.target);
    view.controls.target.copy(view.target);
    view.controls.minDistance = view.near / 6;
    view.controls.maxDistance = view.far * 3;
    view.controls.update();
    view.dirty = true;
  }

  // the camera's distance: the fit for the explosion's present extent times the user's zoom
  function cameraDistance(view) {
    var e = view.explode || 0;
    return (view.near + (view.far - view.near) * e) * view.zoom;
  }

  function button(bar, text, title, onclick) {
    var b = document.createElement("button");
    b.type = "button";
    b.textContent = text;
    b.title = title;
    b.addEventListener("click", onclick);
    bar.appendChild(b);
    return b;
  }

  function makeView(fig, spec, kind) {
    var img = fig.querySelector("img");
    var canvas = document.createElement("canvas");
    canvas.tabIndex = 0;
    canvas.setAttribute("role", "img");
    canvas.setAttribute("aria-label", (img && img.alt ? img.alt + ": " : "") + "3D view, drag to turn");
    var view = {
      fig: fig, canvas: canvas, ctx: canvas.getContext("2d"), spec: spec, kind: kind,
      cam: spec.camera, aspect: kind === "step" ? data.aspect.step : data.aspect.cover,
      scene: new THREE.Scene(), camera: new THREE.PerspectiveCamera(FOV, 1, 0.1, 1000),
      visible: false, dirty: true, playing: true, clock: 0, frames: 0
    };
    addLights(view.scene);
    var form = data.forms[spec.form];
    var lo = new THREE.Vector3(0, 0, 0), hi = vec(form.dims);
    var box = new THREE.Box3(lo.clone(), hi.clone()), wide = null;
    if (kind === "step") {
      for (var i = 0; i < spec.present.length; i++)
        view.scene.add(pieceObject(spec.form, spec.present[i], data.colors[spec.present[i]].muted));
      view.moving = pieceObject(spec.form, spec.piece, data.colors[spec.piece].piece);
      view.scene.add(view.moving);
      var g = geometry(spec.form, spec.piece);
      if (spec.path) {
        view.path = vec(spec.path);
        box.union(new THREE.Box3(vec(g.lo).add(view.path), vec(g.hi).add(view.path)));
        // the arrow: from where the piece starts to where it ends, through its centre, drawn over
        var start = spec.kind === "insert" ? g.centre.clone().add(view.path) : g.centre.clone();
        var len = view.path.length();
        var dir = view.path.clone().normalize().multiplyScalar(spec.kind === "insert" ? -1 : 1);
        var arrow = arrowObject(start, dir, len);
        view.scene.add(arrow);
      } else {
        view.playing = false;
      }
    } else {
      view.pieces = [];
      wide = box.clone();
      for (var j = 0; j < form.pieces.length; j++) {
        var p = form.pieces[j], obj = pieceObject(spec.form, p.id, data.colors[p.id].piece);
        view.pieces.push({ obj: obj, offset: vec(p.explode) });
        var pg = geometry(spec.form, p.id);
        wide.union(new THREE.Box3(vec(pg.lo).add(vec(p.explode)), vec(pg.hi).add(vec(p.explode))));
        view.scene.add(obj);
      }
    }
    view.box = box;
    view.wideBox = wide;
    view.target = (wide || box).getCenter(new THREE.Vector3());
    view.controls = new THREE.OrbitControls(view.camera, canvas);
    // a vertical swipe scrolls the page (a manual is one view per step, full width on a phone);
    // a sideways one turns the view, two fingers zoom
    canvas.style.touchAction = "pan-y";
    view.controls.enableDamping = false;
    view.controls.enableZoom = false; // until a click into the view: the wheel scrolls the page
    view.controls.addEventListener("change", function () {
      view.dirty = true;
    });
    view.controls.addEventListener("end", function () {
      // what the user zoomed to, relative to the fit, is kept while the explosion moves
      view.zoom = view.camera.position.distanceTo(view.controls.target) / (cameraDistance(view) / view.zoom);
    });
    canvas.addEventListener("pointerdown", function () {
      view.controls.enableZoom = true;
      canvas.focus();
    });
    canvas.addEventListener("pointerleave", function () {
      view.controls.enableZoom = false;
    });
    canvas.addEventListener("touchstart", function () {
      view.controls.enableZoom = true;
    }, { passive: true });
    placeCamera(view);

    var bar = document.createElement("div");
    bar.className = "viewbar";
    if (view.playing || kind === "cover") {
      view.playBtn = button(bar, "Pause", "stop or restart the motion", function () {
        view.playing = !view.playing;
        view.playBtn.textContent = view.playing ? "Pause" : "Play";
        view.dirty = true;
      });
    }
    if (kind === "cover") {
      var label = document.createElement("label");
      label.textContent = "Explode";
      view.slider = document.createElement("input");
      view.slider.type = "range";
      view.slider.min = "0";
      view.slider.max = "100";
      view.slider.value = "0";
      view.slider.addEventListener("input", function () {
        view.playing = false;
        view.playBtn.textContent = "Play";
        view.explode = Number(view.slider.value) / 100;
        view.dirty = true;
      });
      label.appendChild(view.slider);
      bar.appendChild(label);
      view.explode = 0;
    }
    button(bar, "Reset view", "back to the picture's viewpoint", function () {
      placeCamera(view);
    });
    view.pictureBtn = button(bar, "Picture", "show the picture instead of the 3D view", function () {
      var pic = fig.classList.toggle("picture");
      view.pictureBtn.textContent = pic ? "3D view" : "Picture";
      view.dirty = true;
    });
    var hint = document.createElement("span");
    hint.textContent = "drag: turn; click, then scroll (or pinch): zoom";
    bar.appendChild(hint);

    fig.insertBefore(canvas, img ? img.nextSibling : fig.firstChild);
    fig.insertBefore(bar, canvas.nextSibling);
    view.bar = bar;
    fig.classList.add("live");
    fig.setAttribute("data-live", "1");
    return view;
  }

  // position of the moving piece / the explosion at time t (s) of its loop
  function animate(view, dt) {
    if (view.playing) view.clock += dt;
    if (view.kind === "step" && view.path) {
      var period = HOLD_START_S + MOVE_S + HOLD_END_S;
      var t = view.clock % period, s = ease(Math.min(1, Math.max(0, (t - HOLD_START_S) / MOVE_S)));
      var k = view.spec.kind === "insert" ? 1 - s : s;
      view.moving.position.copy(view.path).multiplyScalar(k);
    } else if (view.kind === "cover") {
      if (view.playing) {
        var cycle = 2 * (EXPLODE_S + EXPLODE_HOLD_S), u = view.clock % cycle, e;
        if (u < EXPLODE_HOLD_S) e = 0;
        else if (u < EXPLODE_HOLD_S + EXPLODE_S) e = ease((u - EXPLODE_HOLD_S) / EXPLODE_S);
        else if (u < 2 * EXPLODE_HOLD_S + EXPLODE_S) e = 1;
        else e = 1 - ease((u - 2 * EXPLODE_HOLD_S - EXPLODE_S) / EXPLODE_S);
        view.explode = e;
        view.slider.value = String(Math.round(100 * e));
      }
      for (var i = 0; i < view.pieces.length; i++)
        view.pieces[i].obj.position.copy(view.pieces[i].offset).multiplyScalar(view.explode);
      var eye = view.camera.position.clone().sub(view.controls.target);
      view.camera.position.copy(view.controls.target).addScaledVector(eye.normalize(), cameraDistance(view));
    }
  }

  function fit(view) {
    var dpr = Math.min(window.devicePixelRatio || 1, MAX_DPR);
    var w = Math.max(1, Math.round(view.canvas.clientWidth * dpr));
    var h = Math.max(1, Math.round(w * view.aspect));
    if (view.canvas.width !== w || view.canvas.height !== h) {
      view.canvas.width = w;
      view.canvas.height = h;
      view.canvas.style.height = Math.round(h / dpr) + "px";
      view.dirty = true;
    }
  }

  function draw(view) {
    var w = view.canvas.width, h = view.canvas.height;
    if (w > glW || h > glH) {
      glW = Math.max(w, glW);
      glH = Math.max(h, glH);
      renderer.setSize(glW, glH, false);
    }
    renderer.setViewport(0, 0, w, h);
    renderer.setScissor(0, 0, w, h);
    renderer.setScissorTest(true);
    view.camera.aspect = w / h;
    view.camera.updateProjectionMatrix();
    renderer.render(view.scene, view.camera);
    // WebGL's rows start at the bottom: the view is the buffer's lowest h rows
    view.ctx.drawImage(glCanvas, 0, glH - h, w, h, 0, 0, w, h);
    view.frames += 1;
    view.fig.setAttribute("data-frames", String(view.frames));
  }

  // ------------------------------------------------------------ start
  var specs = {};
  (data.steps || []).forEach(function (s) {
    specs[s.view] = { spec: s, kind: "step" };
  });
  (data.covers || []).forEach(function (s) {
    specs[s.view] = { spec: s, kind: "cover" };
  });
  var views = [], failed = false;

  // back to the pictures: on an error in the view (then "error" and the error goes on to the
  // console) or when the browser takes the WebGL context away ("off")
  function giveUp(s, detail) {
    failed = true;
    views.forEach(function (v) {
      v.fig.classList.remove("live");
      v.fig.removeAttribute("data-live");
      if (v.canvas.parentNode) v.canvas.parentNode.removeChild(v.canvas);
      if (v.bar && v.bar.parentNode) v.bar.parentNode.removeChild(v.bar);
    });
    state(s, detail);
  }
  glCanvas.addEventListener("webglcontextlost", function () {
    giveUp("off", "the browser took the WebGL context away: the pictures stay");
  });

  var figs = document.querySelectorAll("figure[data-view]");
  try {
    for (var i = 0; i < figs.length; i++) {
      var entry = specs[figs[i].getAttribute("data-view")];
      if (entry) views.push(makeView(figs[i], entry.spec, entry.kind));
    }
  } catch (e) {
    giveUp("error", String(e));
    throw e;
  }

  if ("IntersectionObserver" in window) {
    var byCanvas = new Map();
    views.forEach(function (v) {
      byCanvas.set(v.canvas, v);
    });
    var io = new IntersectionObserver(function (entries) {
      entries.forEach(function (e) {
        var v = byCanvas.get(e.target);
        v.visible = e.isIntersecting;
        if (v.visible) v.dirty = true;
      });
    }, { rootMargin: "200px 0px" });
    views.forEach(function (v) {
      io.observe(v.canvas);
    });
  } else {
    views.forEach(function (v) {
      v.visible = true;
    });
  }

  var last = null;
  function frame(now) {
    if (failed) return;
    var dt = last === null ? 0 : Math.min(0.1, (now - last) / 1000);
    last = now;
    try {
      for (var i = 0; i < views.length; i++) {
        var v = views[i];
        if (!v.visible || v.fig.classList.contains("picture")) continue;
        fit(v);
        var moving = v.playing && (v.kind === "cover" || v.path);
        if (moving || v.dirty) {
          animate(v, dt);
          draw(v);
          v.dirty = false;
        }
      }
    } catch (e) {
      giveUp("error", String(e));
      throw e;
    }
    window.requestAnimationFrame(frame);
  }
  window.addEventListener("resize", function () {
    views.forEach(function (v) {
      v.dirty = true;
    });
  });
  root.setAttribute("data-viewer-views", String(views.length));
  state("ready");
  window.requestAnimationFrame(frame);
})();
