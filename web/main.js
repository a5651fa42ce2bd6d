// Loads the wasm-bindgen glue (app.js + app_bg.wasm, made by web/build.sh) and starts the app.
import init, { start, panic_message } from './app.js';

const status = document.getElementById('status');

function fail(message) {
  status.className = 'error';
  status.textContent = 'aeroservo stopped:\n' + message;
  status.style.display = 'block';
}

try {
  await init();
  await start('aeroservo_canvas');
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
