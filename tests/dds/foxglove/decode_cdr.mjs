// Test helper: decodes CDR samples with Foxglove's own code, as Foxglove Studio does for an MCAP
// channel of schema encoding "ros2msg" and message encoding "cdr".
// Input (argv[2]): JSON array of {"type": "pkg/msg/Name", "definition": "<concatenated .msg>",
// "cdr_hex": "<bytes>"}. Output: one JSON line per sample, the decoded message (bigint as string,
// typed arrays as arrays, NaN/Infinity as null), or {"error": "..."}.
import { readFileSync } from "node:fs";
import { parse as parseMessageDefinition } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const inputs = JSON.parse(readFileSync(process.argv[2], "utf8"));
const plain = (v) => {
  if (typeof v === "bigint") return v.toString();
  if (typeof v === "number") return Number.isFinite(v) ? v : null;
  if (ArrayBuffer.isView(v)) return Array.from(v, plain);
  if (Array.isArray(v)) return v.map(plain);
  if (v !== null && typeof v === "object") {
    const out = {};
    for (const [k, x] of Object.entries(v)) out[k] = plain(x);
    return out;
  }
  return v;
};
for (const input of inputs) {
  try {
    const definitions = parseMessageDefinition(input.definition, { ros2: true });
    const reader = new MessageReader(definitions);
    const bytes = Uint8Array.from(Buffer.from(input.cdr_hex, "hex"));
    process.stdout.write(JSON.stringify({ type: input.type, message: plain(reader.readMessage(bytes)) }) + "\n");
  } catch (e) {
    process.stdout.write(JSON.stringify({ type: input.type, error: String(e && e.stack ? e.stack : e) }) + "\n");
  }
}
