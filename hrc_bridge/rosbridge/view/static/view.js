// The live view: a plain rosbridge v2 client over the server this page came from.
// ?url=ws://host:port overrides the server.
'use strict';
const query = new URLSearchParams(location.search);
const url = query.get('url') || ('ws://' + location.host + '/');
const view = window.hrcView = {decisions: [], arms: {}, builder: null, images: {left: 0, right: 0},
                               presses: [], errors: [], connected: false, player: null};
let ws = null;
let nextId = 1;
const handlers = {};

function send(msg) { if (ws && ws.readyState === 1) ws.send(JSON.stringify(msg)); }

function subscribe(topic, type, cb, extra) {
  handlers[topic] = cb;
  send(Object.assign({op: 'subscribe', id: 'view:' + (nextId++), topic, type}, extra || {}));
}

function b64bytes(s) {
  const bin = atob(s);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}

function drawImage(canvasId, msg) {
  const canvas = document.getElementById(canvasId);
  const data = b64bytes(msg.data);
  const w = msg.width, h = msg.height;
  if (!w || !h) return;
  canvas.width = w; canvas.height = h;
  const ctx = canvas.getContext('2d');
  const img = ctx.createImageData(w, h);
  const enc = msg.encoding;
  const ch = (enc === 'mono8' || enc === '8UC1') ? 1 : (enc === 'rgba8' || enc === 'bgra8') ? 4 : 3;
  const bgr = enc.startsWith('bgr');
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      const s = y * msg.step + x * ch, d = (y * w + x) * 4;
      if (ch === 1) { img.data[d] = img.data[d + 1] = img.data[d + 2] = data[s]; }
      else {
        img.data[d] = data[s + (bgr ? 2 : 0)]; img.data[d + 1] = data[s + 1];
        img.data[d + 2] = data[s + (bgr ? 0 : 2)];
      }
      img.data[d + 3] = 255;
    }
  }
  ctx.putImageData(img, 0, 0);
}

function showArm(arm, msg) {
  view.arms[arm] = msg;
  const el = document.getElementById('state-' + arm);
  el.textContent = `${msg.state}  ${msg.action}  ${msg.object}`;
  el.className = 'state ' + msg.state;
}

function plot() {
  const canvas = document.getElementById('plot');
  const ctx = canvas.getContext('2d');
  const W = canvas.width, H = canvas.height, pad = 28;
  ctx.clearRect(0, 0, W, H);
  ctx.strokeStyle = '#999'; ctx.fillStyle = '#444'; ctx.font = '11px sans-serif';
  ctx.beginPath(); ctx.moveTo(pad, 4); ctx.lineTo(pad, H - pad); ctx.lineTo(W - 4, H - pad); ctx.stroke();
  ctx.fillText('1', 12, 10); ctx.fillText('0', 12, H - pad); ctx.fillText('p_H', 2, H / 2);
  const d = view.decisions;
  if (!d.length) return;
  const t0 = d[0].start.secs + d[0].start.nsecs * 1e-9;
  const t = (m) => m.end.secs + m.end.nsecs * 1e-9 - t0;
  const tmax = Math.max(1, t(d[d.length - 1]));
  ctx.fillText('sim time ' + tmax.toFixed(0) + ' s', W - 90, H - 8);
  const X = (v) => pad + (W - pad - 8) * v / tmax, Y = (p) => (H - pad) - (H - pad - 6) * p;
  ctx.strokeStyle = '#1565c0'; ctx.lineWidth = 2; ctx.beginPath();
  ctx.moveTo(X(0), Y(d[0].p_h_before));
  for (const m of d) ctx.lineTo(X(t(m)), Y(m.p_h));
  ctx.stroke();
  ctx.fillStyle = '#1565c0';
  for (const m of d) { ctx.beginPath(); ctx.arc(X(t(m)), Y(m.p_h), 3, 0, 7); ctx.fill(); }
}

function addDecision(msg) {
  if (view.decisions.some((m) => m.step === msg.step && m.action === msg.action)) return;
  view.decisions.push(msg);
  const row = document.createElement('tr');
  row.innerHTML = `<td>${msg.step}</td><td>${msg.action}</td>` +
                  `<td class="${msg.observation}">${msg.observation}</td><td>${msg.p_h.toFixed(2)}</td>`;
  document.querySelector('#history tbody').appendChild(row);
  plot();
}

function press(arm, button) {
  const topic = `/sim/digital_io/${arm}_${button}_button/state`;
  send({op: 'advertise', topic, type: 'baxter_core_msgs/DigitalIOState'});
  send({op: 'publish', topic, msg: {state: 1, isInputOnly: true}});
  send({op: 'publish', topic, msg: {state: 0, isInputOnly: true}});
  view.presses.push([arm, button]);
}

function player(command) { send({op: 'publish', topic: '/view/player/command', msg: {data: command}}); }

function connect() {
  ws = new WebSocket(url);
  ws.onopen = () => {
    view.connected = true;
    document.getElementById('conn').textContent = 'connected to ' + url;
    document.getElementById('conn').className = 'ok';
    subscribe('/baxter_aruco_left/result', 'sensor_msgs/Image', (m) => { view.images.left++; drawImage('cam-left', m); },
              {throttle_rate: 500, queue_length: 1});
    subscribe('/hsv_detector/image_result', 'sensor_msgs/Image', (m) => { view.images.right++; drawImage('cam-right', m); },
              {throttle_rate: 500, queue_length: 1});
    subscribe('/action_provider/left/state', 'human_robot_collaboration_msgs/ArmState', (m) => showArm('left', m));
    subscribe('/action_provider/right/state', 'human_robot_collaboration_msgs/ArmState', (m) => showArm('right', m));
    subscribe('/builder/state', 'std_msgs/String', (m) => {
      view.builder = m.data;
      let text = m.data;
      try { text = JSON.stringify(JSON.parse(m.data), null, 1); } catch (e) { /* not JSON: as is */ }
      document.getElementById('builder').textContent = text;
    });
    subscribe('/supportive_controller/decision', 'hrc_bridge_msgs/SupportiveDecision', addDecision);
    subscribe('/view/player/status', 'std_msgs/String', (m) => {
      view.player = JSON.parse(m.data);
      document.getElementById('player').hidden = false;
      document.getElementById('position').textContent =
        `${view.player.state} ${view.player.position.toFixed(1)} / ${view.player.duration.toFixed(1)} s`;
    });
    send({op: 'advertise', topic: '/view/player/command', type: 'std_msgs/String'});
  };
  ws.onmessage = (ev) => {
    const msg = JSON.parse(ev.data);
    if (msg.op === 'publish' && handlers[msg.topic]) handlers[msg.topic](msg.msg);
    else if (msg.op === 'status' && msg.level === 'error') view.errors.push(msg.msg);
  };
  ws.onclose = () => {
    view.connected = false;
    document.getElementById('conn').textContent = 'disconnected, retrying';
    document.getElementById('conn').className = 'bad';
    setTimeout(connect, 1000);
  };
}

for (const arm of ['left', 'right']) {
  for (const button of ['upper', 'lower']) {
    document.getElementById(`btn-${arm}-${button}`).onclick = () => press(arm, button);
  }
}
document.getElementById('play').onclick = () => player('play');
document.getElementById('pause').onclick = () => player('pause');
document.getElementById('restart').onclick = () => player('restart');
document.getElementById('rate').onchange = (e) => player('rate ' + e.target.value);
connect();
plot();
