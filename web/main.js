// Loads the wasm-bindgen glue (app.js + app_bg.wasm, made by web/build.sh) and starts the app.
import init, { start, panic_message } from './app.js';

const status = document.getElementById('status');

function fail(message) {
  status.className = 'error';
  status.textContent = 'aeroservo stopped:\n' + message;
  status.style.display = 'block';
}

try {
  // Load timings (ms after navigation start), read by web/test/browser-test.mjs.
  const load = (window.__aeroservoLoad = {});
  load.scriptMs = performance.now();
  await init();
  load.wasmReadyMs = performance.now(); // fetched, compiled and instantiated
  await start('aeroservo_canvas');
  load.startedMs = performance.now(); // the app created (its first frame follows)
  status.style.display = 'none';
  // A panic inside the app leaves a frozen canvas: show the message instead.
  const watch = setInterval(() => {
    const msg = panic_message();
    if (msg !== undefined && msg !== null) {
      clearInterval(watch);
      fail(msg);
    }
  }, 1000);
} catch (e) {
  console.error(e);
  fail(String(e && e.message ? e.message : e));
}
