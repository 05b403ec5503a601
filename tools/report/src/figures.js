// Interactive line figures on a 2-D canvas: hover shows every series' value at the nearest
// sample, drag zooms the abscissa (the ordinate follows the visible data), double-click zooms
// out, a click on a time axis moves the replay there; the replay's time is drawn as a line.

const PALETTE = ['#2f6fdf', '#e4572e', '#17a398', '#f3a712', '#8e44ad', '#5d6d7e', '#c0392b', '#27ae60'];

function niceStep(range, n) {
  const raw = range / Math.max(n, 1);
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  const f = raw / p;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p;
}

function fmt(v) {
  if (!Number.isFinite(v)) return String(v);
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(2);
  return Number(v.toPrecision(4)).toString();
}

// index of the last sample with x[i] <= v (0 if none)
function lowerIndex(x, v) {
  let lo = 0;
  let hi = x.length - 1;
  if (hi < 0 || v <= x[0]) return 0;
  if (v >= x[hi]) return hi;
  while (hi - lo > 1) {
    const m = (lo + hi) >> 1;
    if (x[m] <= v) lo = m;
    else hi = m;
  }
  return lo;
}

function makeFigure(parent, fig, opts) {
  const box = document.createElement('div');
  box.className = 'figure';
  const h = document.createElement('h3');
  h.textContent = fig.title;
  const canvas = document.createElement('canvas');
  canvas.setAttribute('aria-label', fig.title);
  const tip = document.createElement('div');
  tip.className = 'tip';
  box.append(h, canvas, tip);
  parent.append(box);
  const ctx = canvas.getContext('2d');
  let xmin = Infinity;
  let xmax = -Infinity;
  for (const s of fig.series) {
    if (s.x.length) {
      xmin = Math.min(xmin, s.x[0]);
      xmax = Math.max(xmax, s.x[s.x.length - 1]);
    }
  }
  if (!(xmax > xmin)) {
    xmin = 0;
    xmax = 1;
  }
  const full = [xmin, xmax];
  let view = [xmin, xmax];
  let hover = null;
  let drag = null;
  let cursor = null;
  const pad = { l: 62, r: 12, t: 10, b: 36 };

  function yRange() {
    let lo = Infinity;
    let hi = -Infinity;
    for (const s of fig.series) {
      const a = lowerIndex(s.x, view[0]);
      const b = Math.min(lowerIndex(s.x, view[1]) + 1, s.x.length - 1);
      for (let i = a; i <= b; i++) {
        const y = s.y[i];
        if (Number.isFinite(y)) {
          lo = Math.min(lo, y);
          hi = Math.max(hi, y);
        }
      }
    }
    if (!Number.isFinite(lo)) return [-1, 1];
    if (hi - lo < 1e-12 * Math.max(1, Math.abs(hi))) {
      const d = Math.abs(hi) * 0.05 || 1;
      return [lo - d, hi + d];
    }
    const m = 0.05 * (hi - lo);
    return [lo - m, hi + m];
  }

  function draw() {
    const dpr = window.devicePixelRatio || 1;
    const W = canvas.clientWidth;
    const H = canvas.clientHeight;
    if (canvas.width !== Math.round(W * dpr) || canvas.height !== Math.round(H * dpr)) {
      canvas.width = Math.round(W * dpr);
      canvas.height = Math.round(H * dpr);
    }
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W, H);
    const [y0, y1] = yRange();
    const pw = W - pad.l - pad.r;
    const ph = H - pad.t - pad.b;
    const X = (x) => pad.l + ((x - view[0]) / (view[1] - view[0])) * pw;
    const Y = (y) => pad.t + (1 - (y - y0) / (y1 - y0)) * ph;
    ctx.font = '11px system-ui, sans-serif';
    ctx.strokeStyle = '#e3e6ec';
    ctx.fillStyle = '#5b6475';
    ctx.lineWidth = 1;
    const sx = niceStep(view[1] - view[0], 7);
    ctx.textAlign = 'center';
    // ticks as integer multiples of the step (no accumulated rounding: 0 prints as 0)
    for (let k = Math.ceil(view[0] / sx); k * sx <= view[1] + 1e-9 * sx; k++) {
      const v = k * sx;
      ctx.beginPath();
      ctx.moveTo(X(v), pad.t);
      ctx.lineTo(X(v), pad.t + ph);
      ctx.stroke();
      ctx.fillText(fmt(v), X(v), pad.t + ph + 14);
    }
    const sy = niceStep(y1 - y0, 5);
    ctx.textAlign = 'right';
    for (let k = Math.ceil(y0 / sy); k * sy <= y1 + 1e-9 * sy; k++) {
      const v = k * sy;
      ctx.beginPath();
      ctx.moveTo(pad.l, Y(v));
      ctx.lineTo(pad.l + pw, Y(v));
      ctx.stroke();
      ctx.fillText(fmt(v), pad.l - 5, Y(v) + 4);
    }
    ctx.textAlign = 'center';
    ctx.fillText(fig.x_label, pad.l + pw / 2, H - 4);
    ctx.save();
    ctx.translate(12, pad.t + ph / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.fillText(fig.y_label, 0, 0);
    ctx.restore();
    ctx.strokeStyle = '#9aa3b2';
    ctx.strokeRect(pad.l, pad.t, pw, ph);
    ctx.save();
    ctx.beginPath();
    ctx.rect(pad.l, pad.t, pw, ph);
    ctx.clip();
    fig.series.forEach((s, k) => {
      ctx.strokeStyle = PALETTE[k % PALETTE.length];
      ctx.lineWidth = 1.3;
      ctx.beginPath();
      const a = Math.max(lowerIndex(s.x, view[0]) - 1, 0);
      const b = Math.min(lowerIndex(s.x, view[1]) + 2, s.x.length);
      let pen = false;
      for (let i = a; i < b; i++) {
        if (!Number.isFinite(s.y[i])) {
          pen = false;
          continue;
        }
        if (pen) ctx.lineTo(X(s.x[i]), Y(s.y[i]));
        else ctx.moveTo(X(s.x[i]), Y(s.y[i]));
        pen = true;
      }
      ctx.stroke();
    });
    if (fig.time_axis && cursor !== null && cursor >= view[0] && cursor <= view[1]) {
      ctx.strokeStyle = 'rgba(20,20,20,0.55)';
      ctx.setLineDash([4, 3]);
      ctx.beginPath();
      ctx.moveTo(X(cursor), pad.t);
      ctx.lineTo(X(cursor), pad.t + ph);
      ctx.stroke();
      ctx.setLineDash([]);
    }
    if (hover !== null) {
      ctx.strokeStyle = 'rgba(47,111,223,0.6)';
      ctx.beginPath();
      ctx.moveTo(X(hover), pad.t);
      ctx.lineTo(X(hover), pad.t + ph);
      ctx.stroke();
    }
    if (drag && Math.abs(drag.x1 - drag.x0) > 2) {
      ctx.fillStyle = 'rgba(47,111,223,0.15)';
      ctx.fillRect(Math.min(drag.x0, drag.x1), pad.t, Math.abs(drag.x1 - drag.x0), ph);
    }
    ctx.restore();
    // legend
    ctx.textAlign = 'left';
    let lx = pad.l + 8;
    fig.series.forEach((s, k) => {
      ctx.fillStyle = PALETTE[k % PALETTE.length];
      ctx.fillRect(lx, pad.t + 6, 12, 3);
      ctx.fillStyle = '#1d2330';
      ctx.fillText(s.label, lx + 16, pad.t + 11);
      lx += 24 + ctx.measureText(s.label).width;
    });
  }

  const toX = (px) => {
    const pw = canvas.clientWidth - pad.l - pad.r;
    return view[0] + ((px - pad.l) / pw) * (view[1] - view[0]);
  };
  const localX = (e) => e.clientX - canvas.getBoundingClientRect().left;

  canvas.addEventListener('mousemove', (e) => {
    const px = localX(e);
    if (drag) drag.x1 = px;
    hover = toX(px);
    // the nearest sample of each series (the first one's abscissa heads the list)
    const lines = [];
    for (const s of fig.series) {
      if (!s.x.length) continue;
      let i = lowerIndex(s.x, hover);
      if (i + 1 < s.x.length && Math.abs(s.x[i + 1] - hover) < Math.abs(s.x[i] - hover)) i += 1;
      if (!lines.length) lines.push(`${fig.x_label.split(' [')[0]} = ${Number(s.x[i].toPrecision(7))}`);
      lines.push(`${s.label}: ${fmt(s.y[i])}`);
    }
    tip.textContent = lines.join('\n');
    tip.style.display = 'block';
    const left = px + 14 + 170 > canvas.clientWidth ? px - 180 : px + 14;
    tip.style.left = `${left + canvas.offsetLeft}px`;
    tip.style.top = `${canvas.offsetTop + 16}px`;
    draw();
  });
  canvas.addEventListener('mouseleave', () => {
    hover = null;
    drag = null;
    tip.style.display = 'none';
    draw();
  });
  canvas.addEventListener('mousedown', (e) => {
    drag = { x0: localX(e), x1: localX(e) };
  });
  canvas.addEventListener('mouseup', (e) => {
    if (!drag) return;
    const d = drag;
    drag = null;
    if (Math.abs(d.x1 - d.x0) > 4) {
      const a = toX(Math.min(d.x0, d.x1));
      const b = toX(Math.max(d.x0, d.x1));
      if (b > a) view = [a, b];
    } else if (fig.time_axis && opts.onTime) {
      opts.onTime(toX(localX(e)));
    }
    draw();
  });
  canvas.addEventListener('dblclick', () => {
    view = full.slice();
    draw();
  });
  return {
    draw,
    setCursor(t) {
      cursor = t;
    },
    box,
    zoom: () => view.slice(),
  };
}

export function makeFigures(parent, figures, opts = {}) {
  const list = figures.map((f) => makeFigure(parent, f, opts));
  // cursor redraws at most every 100 ms (playback moves it every animation frame)
  let pending = false;
  let last = 0;
  const redraw = () => {
    if (pending) return;
    pending = true;
    const wait = Math.max(0, 100 - (performance.now() - last));
    setTimeout(() => {
      pending = false;
      last = performance.now();
      list.forEach((f) => f.draw());
    }, wait);
  };
  list.forEach((f) => f.draw());
  window.addEventListener('resize', redraw);
  return {
    list,
    setTime(t) {
      list.forEach((f) => f.setCursor(t));
      redraw();
    },
  };
}
