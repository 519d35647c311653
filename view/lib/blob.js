// Reads what the view needs from a model blob (firmware/include/mocap/blob.h): the skeleton (names,
// parents, rest offsets, which joints the pose lines carry) and the rig (each camera's K, size and
// camera_from_world). Only the header, the section table and those two sections are read; the
// header CRC is checked so that a file that is not a blob is refused in one line.
'use strict';

const fs = require('fs');

const kMagic = 'LLEMOCAP';
const kHeaderSize = 640;
const kMaxFormatVersion = 6;
const kSectionEntrySize = 32;
const kSectionsOffset = 128;
const kSectionRig = 5;
const kSectionSkeleton = 6;
const kSectionMetadata = 8;
const kCameraSize = 256;
const kJointSize = 88;
const kPoseEncodings = { 1: 'rot6d', 2: 'unit-direction' };

let crcTable = null;
function crc32(bytes) {
  if (crcTable === null) {
    crcTable = new Uint32Array(256);
    for (let n = 0; n < 256; ++n) {
      let c = n;
      for (let k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
      crcTable[n] = c >>> 0;
    }
  }
  let c = 0xffffffff;
  for (let i = 0; i < bytes.length; ++i) c = crcTable[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

function cString(buf, offset, size) {
  const end = buf.indexOf(0, offset);
  return buf.toString('latin1', offset, end < 0 || end > offset + size ? offset + size : end);
}

function floats(buf, offset, count, width) {
  const out = [];
  for (let i = 0; i < count; ++i)
    out.push(width === 8 ? buf.readDoubleLE(offset + 8 * i) : buf.readFloatLE(offset + 4 * i));
  return out;
}

// Returns {format_version, protocol, pose_encoding, joints: [...], cameras: [...]}; throws an Error
// whose message names the file and what is wrong.
function readBlob(path) {
  let buf;
  try {
    buf = fs.readFileSync(path);
  } catch (e) {
    throw new Error(`--blob ${path}: cannot read: ${e.code || e.message}`);
  }
  const fail = (what) => {
    throw new Error(`--blob ${path}: ${what}`);
  };
  if (buf.length < kHeaderSize || buf.toString('latin1', 0, 8) !== kMagic) fail('not a model blob (magic)');
  const version = buf.readUInt32LE(8);
  if (version < 1 || version > kMaxFormatVersion) fail(`format_version ${version} (this view reads 1..${kMaxFormatVersion})`);
  if (buf.readUInt32LE(12) !== kHeaderSize) fail(`header_size ${buf.readUInt32LE(12)}, expected ${kHeaderSize}`);
  const header = Buffer.from(buf.subarray(0, kHeaderSize));
  const headerCrc = header.readUInt32LE(24);
  header.writeUInt32LE(0, 24);
  if (crc32(header) !== headerCrc) fail('header CRC mismatch');
  const m = buf.readUInt32LE(36);
  const poseEncoding = buf.readUInt32LE(72);
  const sectionCount = buf.readUInt32LE(76);
  if (sectionCount > 16) fail(`section_count ${sectionCount}`);
  const sections = {};
  for (let s = 0; s < sectionCount; ++s) {
    const at = kSectionsOffset + kSectionEntrySize * s;
    const id = buf.readUInt32LE(at);
    const offset = Number(buf.readBigUInt64LE(at + 8));
    const size = Number(buf.readBigUInt64LE(at + 16));
    if (offset + size > buf.length) fail(`section ${id} runs past the end of the file`);
    sections[id] = { offset, size };
  }
  const section = (id, name, record) => {
    const s = sections[id];
    if (s === undefined) fail(`no ${name} section`);
    if (s.size % record !== 0) fail(`${name} section of ${s.size} bytes is not whole ${record}-byte records`);
    return s;
  };
  const rig = section(kSectionRig, 'rig', kCameraSize);
  if (rig.size / kCameraSize !== m) fail(`rig section has ${rig.size / kCameraSize} cameras, header m = ${m}`);
  const cameras = [];
  for (let c = 0; c < m; ++c) {
    const at = rig.offset + kCameraSize * c;
    cameras.push({
      name: cString(buf, at, 32),
      width_px: buf.readUInt32LE(at + 32),
      height_px: buf.readUInt32LE(at + 36),
      matrix: floats(buf, at + 40, 9, 8),
      camera_from_world: floats(buf, at + 152, 12, 8),
    });
  }
  const skeleton = section(kSectionSkeleton, 'skeleton', kJointSize);
  const joints = [];
  for (let j = 0; j < skeleton.size / kJointSize; ++j) {
    const at = skeleton.offset + kJointSize * j;
    const parent = buf.readInt32LE(at + 48);
    if (parent >= j) fail(`skeleton joint ${j} has parent ${parent} (parents come first)`);
    joints.push({
      name: cString(buf, at, 48),
      parent,
      active: buf.readUInt32LE(at + 52) !== 0,
      offset_m: floats(buf, at + 56, 3, 4),
      rest_bone_direction: floats(buf, at + 68, 3, 4),
    });
  }
  if (joints.length === 0) fail('the skeleton has no joints');
  const meta = sections[kSectionMetadata];
  return {
    format_version: version,
    protocol: meta !== undefined && meta.size >= 32 ? cString(buf, meta.offset, 32) : '',
    pose_encoding: kPoseEncodings[poseEncoding] || `unknown (${poseEncoding})`,
    joints,
    cameras,
  };
}

module.exports = { readBlob };
