// mocapd's JSON lines (firmware/src/runtime/output.cpp): one object per trigger with a numeric
// "sequence" and a "status" ("ok" lines carry the pose). What the view checks before it forwards a
// line, and the replay file's reading and timing.
'use strict';

const fs = require('fs');

// The parsed line, or a string saying why it is not a pose line.
function parseLine(text) {
  let rec;
  try {
    rec = JSON.parse(text);
  } catch (e) {
    return `not JSON (${e.message})`;
  }
  if (rec === null || typeof rec !== 'object' || Array.isArray(rec)) return 'not a JSON object';
  if (!Number.isInteger(rec.sequence) || rec.sequence < 0) return 'no integer "sequence"';
  if (typeof rec.status !== 'string') return 'no string "status"';
  if (rec.status === 'ok' && !Array.isArray(rec.joints)) return 'an "ok" line without "joints"';
  return rec;
}

// Reads a recorded JSONL file (mocapd's stdout) into [{text, rec}], every non-empty line checked;
// throws an Error naming the file and the first bad line.
function readReplay(path) {
  let text;
  try {
    text = fs.readFileSync(path, 'utf8');
  } catch (e) {
    throw new Error(`--replay ${path}: cannot read: ${e.code || e.message}`);
  }
  const lines = [];
  text.split('\n').forEach((line, i) => {
    if (line.trim() === '') return;
    const rec = parseLine(line);
    if (typeof rec === 'string') throw new Error(`--replay ${path}:${i + 1}: not a mocapd pose line: ${rec}`);
    lines.push({ text: line, rec });
  });
  if (lines.length === 0) throw new Error(`--replay ${path}: no lines`);
  return lines;
}

// Milliseconds from the first line at which each line is due: at `rateHz` if given, else at the
// recorded rate (the lines' trigger_ns; a file without it plays at 30 Hz).
function replaySchedule(lines, rateHz) {
  const t0 = lines[0].rec.trigger_ns;
  const recorded = lines.every((l) => typeof l.rec.trigger_ns === 'number' && l.rec.trigger_ns >= t0);
  return lines.map((l, i) => (rateHz > 0 || !recorded ? (i * 1000) / (rateHz > 0 ? rateHz : 30) : (l.rec.trigger_ns - t0) / 1e6));
}

module.exports = { parseLine, readReplay, replaySchedule };
