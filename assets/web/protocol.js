// The microsnap stream protocol, version 3 (docs/PROTOCOL.md), as the page
// sends it: a hello, frame fragments, gyro batches and a bye, each one
// datagram of at most 1400 bytes, here one WebSocket message each.  Times are
// the page's monotonic clock (performance.now()) in nanoseconds, as BigInt.
const MAGIC = 0x504e534d;
const VERSION = 3;
const HEADER_BYTES = 32;
export const MAX_FRAGMENT_DATA = 1308;
export const MAX_GYRO_PER_BATCH = 41;
export const MAX_NAME_BYTES = 64;
const TYPE = { hello: 1, fragment: 2, gyro: 3, bye: 4 };

const CRC_TABLE = (() => {
  const t = new Uint32Array(256);
  for (let n = 0; n < 256; n++) {
    let c = n;
    for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    t[n] = c >>> 0;
  }
  return t;
})();

// CRC-32 (IEEE 802.3, zlib's): crc32("123456789") is 0xCBF43926.
export function crc32(bytes, crc = 0) {
  let c = (crc ^ 0xffffffff) >>> 0;
  for (let i = 0; i < bytes.length; i++) c = CRC_TABLE[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

// The page's clock in nanoseconds.
export function nowNs() {
  return BigInt(Math.round(performance.now() * 1e6));
}

export function wallNs() {
  return BigInt(Date.now()) * 1000000n;
}

export class StreamEncoder {
  constructor() {
    const r = new Uint32Array(1);
    do crypto.getRandomValues(r);
    while (r[0] === 0);
    this.session = r[0];
    this.sequence = 0;
  }

  // One datagram: the header (its CRC over header and payload) and `payload`.
  datagram(type, payload) {
    const d = new Uint8Array(HEADER_BYTES + payload.length);
    const v = new DataView(d.buffer);
    v.setUint32(0, MAGIC, true);
    v.setUint8(4, VERSION);
    v.setUint8(5, type);
    v.setUint32(8, this.session, true);
    v.setUint32(12, this.sequence, true);
    this.sequence = (this.sequence + 1) >>> 0;
    v.setBigInt64(16, nowNs(), true);
    v.setUint16(24, payload.length, true);
    d.set(payload, HEADER_BYTES);
    v.setUint32(28, crc32(d), true);
    return d;
  }

  // h: {width, height, fx, fy, cx, cy, frameRate, gyroRate, originNs, name,
  // sessionStartWallNs}; no distortion, the identity orientation at originNs.
  hello(h) {
    const name = new TextEncoder().encode(h.name).slice(0, MAX_NAME_BYTES);
    const p = new Uint8Array(150 + name.length);
    const v = new DataView(p.buffer);
    let o = 0;
    const u16 = (x) => { v.setUint16(o, x, true); o += 2; };
    const f64 = (x) => { v.setFloat64(o, x, true); o += 8; };
    const i64 = (x) => { v.setBigInt64(o, x, true); o += 8; };
    u16(h.width);
    u16(h.height);
    [h.fx, h.fy, h.cx, h.cy].forEach(f64);
    v.setUint8(o++, 0);  // no distortion
    [0, 0, 0, 0].forEach(f64);
    f64(h.frameRate);
    f64(h.gyroRate);
    i64(h.originNs);
    [1, 0, 0, 0].forEach(f64);  // camera-to-world at originNs: the identity
    const wall = wallNs();
    i64(wall);
    i64(h.sessionStartWallNs < wall ? h.sessionStartWallNs : wall);
    i64(0n);  // receiver nonce: reserved
    v.setUint8(o++, name.length);
    p.set(name, o);
    return this.datagram(TYPE.hello, p);
  }

  // A JPEG as fragments of at most MAX_FRAGMENT_DATA bytes.
  fragments(jpeg, frameId, captureNs) {
    const count = Math.ceil(jpeg.length / MAX_FRAGMENT_DATA);
    const crc = crc32(jpeg);
    const out = [];
    for (let i = 0; i < count; i++) {
      const offset = i * MAX_FRAGMENT_DATA;
      const data = jpeg.subarray(offset, Math.min(jpeg.length, offset + MAX_FRAGMENT_DATA));
      const p = new Uint8Array(28 + data.length);
      const v = new DataView(p.buffer);
      v.setUint32(0, frameId, true);
      v.setUint16(4, i, true);
      v.setUint16(6, count, true);
      v.setUint32(8, jpeg.length, true);
      v.setUint32(12, crc, true);
      v.setUint32(16, offset, true);
      v.setBigInt64(20, captureNs, true);
      p.set(data, 28);
      out.push(this.datagram(TYPE.fragment, p));
    }
    return out;
  }

  // readings: [{tNs (BigInt, strictly increasing), x, y, z (rad/s, camera frame)}],
  // at most MAX_GYRO_PER_BATCH, spanning at most a second.
  gyro(firstIndex, readings) {
    const p = new Uint8Array(8 + 32 * readings.length);
    const v = new DataView(p.buffer);
    v.setUint32(0, firstIndex, true);
    v.setUint16(4, readings.length, true);
    readings.forEach((r, i) => {
      v.setBigInt64(8 + 32 * i, r.tNs, true);
      v.setFloat64(16 + 32 * i, r.x, true);
      v.setFloat64(24 + 32 * i, r.y, true);
      v.setFloat64(32 + 32 * i, r.z, true);
    });
    return this.datagram(TYPE.gyro, p);
  }

  bye(framesSent, gyroSent) {
    const p = new Uint8Array(8);
    const v = new DataView(p.buffer);
    v.setUint32(0, framesSent, true);
    v.setUint32(4, gyroSent, true);
    return this.datagram(TYPE.bye, p);
  }
}
