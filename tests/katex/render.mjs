// Render math spans with KaTeX in strict mode; used by tests/test_report_katex.py.
// stdin: JSON [{"tex": "...", "display": true|false, "where": "..."}]
// stdout: JSON [{"where": "...", "tex": "...", "error": "..."}] for every span that does not render.
import katex from "katex";

const chunks = [];
for await (const chunk of process.stdin) chunks.push(chunk);
const spans = JSON.parse(Buffer.concat(chunks).toString("utf8"));
const errors = [];
for (const s of spans) {
  try {
    katex.renderToString(s.tex, { displayMode: s.display, strict: "error", throwOnError: true });
  } catch (e) {
    errors.push({ where: s.where, tex: s.tex, error: String(e.message || e) });
  }
}
process.stdout.write(JSON.stringify(errors));
