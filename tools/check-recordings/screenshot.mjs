// Renders a page to PNG through the Chrome DevTools Protocol: navigates an already running
// headless Chromium (--remote-debugging-port) to URL, waits, captures the screen.
//   node --experimental-websocket screenshot.mjs DEVTOOLS_PORT URL OUT.png WAIT_S
import { writeFileSync } from "node:fs";

const [port, url, out, waitS] = process.argv.slice(2);
const targets = await (await fetch(`http://127.0.0.1:${port}/json/list`)).json();
const page = targets.find((t) => t.type === "page");
if (!page) throw new Error("no page target in Chromium");
const ws = new WebSocket(page.webSocketDebuggerUrl);
await new Promise((ok, fail) => { ws.onopen = ok; ws.onerror = fail; });
let next = 0;
const pending = new Map();
ws.onmessage = (e) => {
  const msg = JSON.parse(e.data);
  if (msg.id !== undefined && pending.has(msg.id)) {
    const { ok, fail } = pending.get(msg.id);
    pending.delete(msg.id);
    msg.error ? fail(new Error(JSON.stringify(msg.error))) : ok(msg.result);
  }
};
const send = (method, params = {}) =>
  new Promise((ok, fail) => {
    const id = ++next;
    pending.set(id, { ok, fail });
    ws.send(JSON.stringify({ id, method, params }));
  });
await send("Page.enable");
await send("Page.navigate", { url });
// The viewer is WebAssembly that loads, connects to the gRPC proxy and streams the recording:
// no load event says when it is drawn, so wait a fixed time.
await new Promise((ok) => setTimeout(ok, Number(waitS) * 1000));
const shot = await send("Page.captureScreenshot", { format: "png" });
writeFileSync(out, Buffer.from(shot.data, "base64"));
ws.close();
