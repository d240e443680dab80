// The web sender: this phone's (or any browser's) camera and gyroscope
// streamed to the microsnap that served the page, over a WebSocket carrying
// the protocol's datagrams; microsnap's route to the target shown as it comes
// back.  Camera frames are drawn to a canvas, made gray and JPEG-encoded by
// the browser; the gyroscope comes from the Generic Sensor API's Gyroscope or,
// where that is missing (Safari), from devicemotion's rotationRate.
import { MAX_GYRO_PER_BATCH, StreamEncoder, nowNs, wallNs } from "./protocol.js";

const $ = (id) => document.getElementById(id);
const GYRO_HZ = 60;  // what browsers grant the Generic Sensor API at most
const MAX_BUFFERED_BYTES = 1 << 20;  // frames wait rather than pile up behind a slow link
const MAX_SIDE = { width: 640, height: 480 };

// What the page has done, for the user and for tests (window.microsnapSender).
const state = {
  phase: "idle", error: "", framesSent: 0, framesSkipped: 0, gyroSent: 0, gyroSource: "none",
  bytesSent: 0, answers: 0, lines: 0, lastLine: null, latencies: [], width: 0, height: 0,
};
window.microsnapSender = state;

const token = new URLSearchParams(location.hash.slice(1)).get("token") || "";
let encoder, socket, video, canvas, context, stream, gyro;
let originNs = 0n, sessionStartWallNs = 0n, frameId = 0, nextDue = 0, encoding = false;
let pendingGyro = [], gyroIndex = 0, lastGyroNs = -1n;
// A frame's capture, ms after the origin -> performance.now() then, until its line comes.
const captures = new Map();
const rates = { t: performance.now(), frames: 0, bytes: 0, gyro: 0 };

function fail(message) {
  state.phase = "error";
  state.error = message;
  $("error").textContent = message;
  $("start").textContent = "Start";
  stop(false);
}

function send(datagram) {
  socket.send(datagram);
  state.bytesSent += datagram.length;
  rates.bytes += datagram.length;
}

// Rates in the camera frame (x right, y down, z forward out of the back) from
// the screen frame (x right, y up, z out of the screen): the rear camera
// looks the other way.
function takeGyro(tMs, x, y, z) {
  const tNs = BigInt(Math.round(tMs * 1e6));
  if (tNs <= lastGyroNs || ![x, y, z].every(Number.isFinite)) return;
  lastGyroNs = tNs;
  pendingGyro.push({ tNs, x, y: -y, z: -z });
  rates.gyro++;
}

function startGyro() {
  if ("Gyroscope" in window) {
    try {
      gyro = new Gyroscope({ frequency: GYRO_HZ, referenceFrame: "screen" });
      gyro.addEventListener("reading", () => takeGyro(gyro.timestamp, gyro.x, gyro.y, gyro.z));
      gyro.addEventListener("error", (e) => { $("gyro").textContent = "gyroscope: " + e.error.name; });
      gyro.start();
      state.gyroSource = "Gyroscope";
      return true;
    } catch (e) {
      gyro = null;
    }
  }
  if ("DeviceMotionEvent" in window) {
    window.addEventListener("devicemotion", onMotion);
    state.gyroSource = "devicemotion";
    return true;
  }
  return false;
}

// The gyroscope's rate as it reads, from its first second: what the hello
// announces (a gap is judged against it).  0 when nothing read.
function measureGyroRate() {
  return new Promise((resolve) => {
    const from = performance.now();
    const timer = setInterval(() => {
      const n = pendingGyro.length, waited = performance.now() - from;
      if (n < 30 && waited < 1000) return;
      clearInterval(timer);
      if (n < 3) return resolve(0);
      const span = Number(pendingGyro[n - 1].tNs - pendingGyro[0].tNs) / 1e9;
      resolve(span > 0 ? Math.round((n - 1) / span) : 0);
    }, 50);
  });
}

// devicemotion: degrees per second about the device's axes (beta x, gamma y,
// alpha z), turned into the screen's frame by its orientation.
function onMotion(e) {
  const r = e.rotationRate;
  if (!r || r.alpha === null) return;
  const k = Math.PI / 180;
  const angle = ((screen.orientation && screen.orientation.angle) || 0) * k;
  const dx = r.beta * k, dy = r.gamma * k;
  const sx = dx * Math.cos(angle) + dy * Math.sin(angle);
  const sy = -dx * Math.sin(angle) + dy * Math.cos(angle);
  takeGyro(e.timeStamp, sx, sy, r.alpha * k);
}

function stopGyro() {
  if (gyro) gyro.stop();
  gyro = null;
  window.removeEventListener("devicemotion", onMotion);
}

function helloNow() {
  const hfov = Number($("hfov").value) * Math.PI / 180;
  const fx = state.width / 2 / Math.tan(hfov / 2);
  send(encoder.hello({
    width: state.width, height: state.height, fx, fy: fx,
    cx: (state.width - 1) / 2, cy: (state.height - 1) / 2,
    frameRate: Number($("fps").value), gyroRate: state.gyroRate, originNs,
    name: "web page (" + (navigator.userAgentData?.platform || navigator.platform || "browser") + ")",
    sessionStartWallNs,
  }));
}

// The gyro readings taken so far, in batches of at most 41 within a second.
function flushGyro() {
  while (pendingGyro.length > 0) {
    let n = 1;
    while (n < pendingGyro.length && n < MAX_GYRO_PER_BATCH &&
           pendingGyro[n].tNs - pendingGyro[0].tNs <= 1000000000n) n++;
    send(encoder.gyro(gyroIndex, pendingGyro.slice(0, n)));
    gyroIndex += n;
    state.gyroSent += n;
    pendingGyro = pendingGyro.slice(n);
  }
}

// The frame the video holds now, and when the camera took it.  The video
// frame callback says when its frame was captured, but a busy page may run it
// after a newer frame has come: that one is what a draw would take.  A
// VideoFrame of the video is exactly the frame drawn, and the difference of
// its media time from the callback's moves the capture time with it.
function grabFrame(now, meta) {
  const called = meta.captureTime ?? now;
  if (typeof VideoFrame === "undefined" || meta.mediaTime === undefined) {
    return { source: video, capturedMs: called, close() {} };
  }
  try {
    const frame = new VideoFrame(video);
    return { source: frame, capturedMs: called + frame.timestamp / 1000 - meta.mediaTime * 1000,
             close: () => frame.close() };
  } catch (e) {
    return { source: video, capturedMs: called, close() {} };
  }
}

let lastCaptureNs = -1n;
function onVideoFrame(now, meta) {
  if (state.phase !== "streaming") return;
  scheduleFrame();
  const period = 1000 / Number($("fps").value);
  // Frames at the chosen rate, give or take the camera's jitter; after a stall
  // the rate resumes, it does not catch up.
  if ((meta.captureTime ?? now) + 4 < nextDue) return;
  if (encoding || socket.bufferedAmount > MAX_BUFFERED_BYTES) {
    state.framesSkipped++;
    return;
  }
  const grabbed = grabFrame(now, meta);
  const captureNs = BigInt(Math.round(grabbed.capturedMs * 1e6));
  if (captureNs <= lastCaptureNs || captureNs < originNs) return grabbed.close();  // sent already
  nextDue = Math.max(nextDue + period, grabbed.capturedMs);
  lastCaptureNs = captureNs;
  context.drawImage(grabbed.source, 0, 0, state.width, state.height);
  grabbed.close();
  const image = context.getImageData(0, 0, state.width, state.height);
  const p = image.data;
  for (let i = 0; i < p.length; i += 4) {
    const y = (77 * p[i] + 150 * p[i + 1] + 29 * p[i + 2]) >> 8;  // BT.601 luma
    p[i] = p[i + 1] = p[i + 2] = y;
  }
  context.putImageData(image, 0, 0);
  encoding = true;
  canvas.toBlob(async (blob) => {
    encoding = false;
    if (!blob || state.phase !== "streaming") return;
    const jpeg = new Uint8Array(await blob.arrayBuffer());
    if (state.phase !== "streaming") return;  // stopped meanwhile: the bye has gone
    flushGyro();  // before the frame captured after them
    // The frame's fragments as one message: datagrams back to back.
    const fragments = encoder.fragments(jpeg, frameId, captureNs);
    const message = new Uint8Array(fragments.reduce((n, d) => n + d.length, 0));
    fragments.reduce((at, d) => (message.set(d, at), at + d.length), 0);
    send(message);
    captures.set(Number(captureNs - originNs) / 1e6, Number(captureNs) / 1e6);
    if (captures.size > 500) captures.delete(captures.keys().next().value);
    frameId++;
    state.framesSent++;
    rates.frames++;
  }, "image/jpeg", Number($("quality").value) / 100);
}

function scheduleFrame() {
  if ("requestVideoFrameCallback" in HTMLVideoElement.prototype) {
    video.requestVideoFrameCallback(onVideoFrame);
  } else {
    setTimeout(() => onVideoFrame(performance.now(), {}), 1000 / 60);
  }
}

// A line microsnap wrote for a frame: the route to show, and the latency
// from that frame's capture to now.
function onLine(text) {
  let line;
  try {
    line = JSON.parse(text);
  } catch (e) {
    return;
  }
  state.lines++;
  state.lastLine = line;
  // The line's time has six digits: the frame captured nearest it, within 15 ms
  // (frames are farther apart).
  let best = null;
  for (const t of captures.keys()) {
    if (Math.abs(t - line.t * 1000) < 15 && (best === null || Math.abs(t - line.t * 1000) < Math.abs(best - line.t * 1000))) best = t;
  }
  if (best !== null) {
    state.latencies.push(performance.now() - captures.get(best));
    if (state.latencies.length > 2000) state.latencies.shift();
    captures.delete(best);
  }
  showRoute(line);
}

function showRoute(line) {
  const words = $("guidance");
  const detail = $("route");
  const r = line.route;
  if (!r) {
    words.textContent = "no target";
    detail.textContent = "pick one in microsnap's window (click a feature), or start it with --target AZ,EL";
  } else if (!r.reachable) {
    words.textContent = "target " + r.target + " not reachable";
    detail.textContent = r.why || "";
  } else {
    words.textContent = line.guidance.text;
    detail.textContent = "to target " + r.target + ": " + r.hops + " hops, " +
                         r.length_deg.toFixed(1) + " deg along the graph";
  }
  drawArrow(r && r.reachable ? line.guidance : null);
  $("nodes").textContent = line.nodes + " nodes";
}

function drawArrow(g) {
  const c = $("arrow");
  const x = c.getContext("2d");
  const s = c.width, m = s / 2;
  x.clearRect(0, 0, s, s);
  x.strokeStyle = "#444";
  x.beginPath();
  x.arc(m, m, m - 4, 0, 2 * Math.PI);
  x.stroke();
  if (!g || (g.arrow_x === 0 && g.arrow_y === 0)) return;
  const tipX = m + g.arrow_x * (m - 12), tipY = m + g.arrow_y * (m - 12);
  const a = Math.atan2(g.arrow_y, g.arrow_x);
  x.strokeStyle = x.fillStyle = "#ffb000";
  x.lineWidth = 8;
  x.beginPath();
  x.moveTo(m - g.arrow_x * (m - 30), m - g.arrow_y * (m - 30));
  x.lineTo(tipX - 14 * Math.cos(a), tipY - 14 * Math.sin(a));
  x.stroke();
  x.beginPath();
  x.moveTo(tipX, tipY);
  x.lineTo(tipX - 28 * Math.cos(a - 0.45), tipY - 28 * Math.sin(a - 0.45));
  x.lineTo(tipX - 28 * Math.cos(a + 0.45), tipY - 28 * Math.sin(a + 0.45));
  x.closePath();
  x.fill();
}

function showRates() {
  const now = performance.now();
  const s = (now - rates.t) / 1000;
  if (s <= 0) return;
  const sorted = [...state.latencies].sort((a, b) => a - b);
  const median = sorted.length ? sorted[Math.floor(sorted.length / 2)] : null;
  $("rates").textContent = (rates.frames / s).toFixed(1) + " fps, " +
      (rates.bytes / s / 1000).toFixed(0) + " kB/s, gyro " + (rates.gyro / s).toFixed(0) + " Hz (" +
      state.gyroSource + ")" + (median === null ? "" : ", route " + median.toFixed(0) + " ms after capture");
  $("sent").textContent = state.framesSent + " frames sent (" + state.framesSkipped + " skipped), " +
      state.gyroSent + " gyro readings";
  Object.assign(rates, { t: now, frames: 0, bytes: 0, gyro: 0 });
}

async function start() {
  $("error").textContent = "";
  if (!token) return fail("this page's address has no #token=...: open the address microsnap printed");
  if (!window.isSecureContext) return fail("the page is not in a secure context (https or localhost)");
  state.phase = "starting";
  $("start").textContent = "Stop";
  try {
    // iOS asks for motion only from a tap, and only this way.
    if (typeof DeviceMotionEvent !== "undefined" && DeviceMotionEvent.requestPermission) {
      await DeviceMotionEvent.requestPermission();
    }
    stream = await navigator.mediaDevices.getUserMedia({
      audio: false,
      video: { facingMode: { ideal: "environment" }, width: { ideal: 640 }, height: { ideal: 480 },
               frameRate: { ideal: Number($("fps").value) } },
    });
  } catch (e) {
    return fail("no camera: " + e.name + (e.message ? " (" + e.message + ")" : ""));
  }
  video = $("video");
  video.srcObject = stream;
  await video.play();
  const scale = Math.min(1, MAX_SIDE.width / video.videoWidth, MAX_SIDE.height / video.videoHeight);
  state.width = Math.round(video.videoWidth * scale);
  state.height = Math.round(video.videoHeight * scale);
  canvas = document.createElement("canvas");
  canvas.width = state.width;
  canvas.height = state.height;
  context = canvas.getContext("2d", { willReadFrequently: true });
  state.gyroRate = startGyro() ? await measureGyroRate() : 0;
  if (state.gyroRate === 0) {
    stopGyro();
    state.gyroSource = "none";
    $("gyro").textContent = "no gyroscope readings: the orientation comes from the camera alone";
  }
  const scheme = location.protocol === "https:" ? "wss://" : "ws://";
  socket = new WebSocket(scheme + location.host + "/stream?token=" + encodeURIComponent(token));
  socket.binaryType = "arraybuffer";
  socket.onmessage = (m) => {
    if (typeof m.data === "string") onLine(m.data);
    else state.answers++;
  };
  socket.onclose = (e) => {
    if (state.phase === "streaming" || state.phase === "starting") {
      fail("microsnap closed the connection" + (e.reason ? ": " + e.reason : ""));
    }
  };
  socket.onopen = () => {
    encoder = new StreamEncoder();
    // The stream begins at the gyroscope's latest reading, so that its rate
    // is known from the first frame on; the readings before it are dropped.
    const latest = pendingGyro[pendingGyro.length - 1];
    originNs = latest ? latest.tNs : nowNs();
    pendingGyro = latest ? [latest] : [];
    sessionStartWallNs = wallNs();
    state.phase = "streaming";
    helloNow();
    state.heartbeat = setInterval(helloNow, 1000);
    state.rateTimer = setInterval(showRates, 1000);
    scheduleFrame();
  };
}

function stop(sayBye = true) {
  if (sayBye && socket && socket.readyState === WebSocket.OPEN && encoder) {
    flushGyro();
    send(encoder.bye(state.framesSent, state.gyroSent));
  }
  if (state.phase !== "error") state.phase = "stopped";
  clearInterval(state.heartbeat);
  clearInterval(state.rateTimer);
  stopGyro();
  if (stream) stream.getTracks().forEach((t) => t.stop());
  if (socket && sayBye) socket.close(1000, "stopped");
  if (state.phase === "stopped") $("start").textContent = "Start";
}

for (const id of ["hfov", "fps", "quality"]) {
  const saved = localStorage.getItem("microsnap." + id);
  if (saved !== null) $(id).value = saved;
  $(id).addEventListener("change", () => localStorage.setItem("microsnap." + id, $(id).value));
}
$("start").addEventListener("click", () => (state.phase === "streaming" ? stop() : start()));
window.addEventListener("pagehide", () => stop());
drawArrow(null);
