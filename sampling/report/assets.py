"""The report page's stylesheet and script, inlined so the page works offline from any folder.

Images are never scaled by the browser except by whole numbers: every ``<img>`` has its natural size
(or an integer multiple) as ``width``/``height``, ``max-width: none``, and sits in a container that
scrolls horizontally on a narrow screen instead of shrinking it.
"""

STYLE = """
:root { color-scheme: light; }
body { font-family: system-ui, sans-serif; margin: 1em 1.5em; color: #222; line-height: 1.4; }
h1 { margin-bottom: 0.2em; font-size: 1.5em; } h2 { margin-top: 1.6em; border-bottom: 1px solid #ccc; }
.sub { color: #555; margin-top: 0; }
img { image-rendering: pixelated; max-width: none; display: block; }
a.full { display: inline-block; line-height: 0; border: 1px solid #bbb; }
.scroll { overflow-x: auto; max-width: 100%; }
.grid { display: flex; flex-wrap: wrap; gap: 14px; align-items: flex-start; }
figure { margin: 0; max-width: 100%; } figcaption { font-size: 0.8em; color: #333; margin-top: 2px; }
.bar { margin-top: 3px; font-size: 0.72em; color: #333; }
.bar .ramp { height: 10px; border: 1px solid #999; }
.bar .ticks { position: relative; height: 1.3em; }
.bar .ticks span { position: absolute; transform: translateX(-50%); white-space: nowrap; }
.bar .ticks span.first { transform: none; } .bar .ticks span.last { transform: translateX(-100%); }
table { border-collapse: collapse; font-size: 0.85em; }
th, td { padding: 3px 7px; border-bottom: 1px solid #ddd; text-align: left; vertical-align: top; }
th { background: #f0f0f0; position: sticky; top: 0; }
table.sortable th { cursor: pointer; user-select: none; white-space: nowrap; }
table.sortable th[aria-sort=ascending]::after { content: " ▲"; }
table.sortable th[aria-sort=descending]::after { content: " ▼"; }
table.sortable td { white-space: nowrap; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.front td:first-child { font-weight: bold; }
.note { background: #f7f7e6; padding: 0.5em 1em; border-left: 3px solid #cc9; }
.warn { background: #fbeee6; padding: 0.5em 1em; border-left: 3px solid #d96; }
pre { background: #f4f4f4; padding: 0.6em; overflow-x: auto; white-space: pre; }
nav.toc ol { columns: 2; column-gap: 2em; margin: 0; } nav.toc { font-size: 0.95em; }
.ab-controls { display: flex; flex-wrap: wrap; gap: 0.4em 1.2em; align-items: center; margin: 0.4em 0; }
.ab-stage { position: relative; line-height: 0; }
.ab-stage img { position: absolute; left: 0; top: 0; }
.ab-stage img.ab-a { position: relative; }
.crop-row h3 { font-size: 1em; margin-bottom: 0.3em; }
@media (max-width: 600px) {
  body { margin: 0.6em; } nav.toc ol { columns: 1; } h1 { font-size: 1.25em; }
  table { font-size: 0.78em; }
}
"""

SCRIPT = """
(function () {
  function cellValue(td) {
    var v = td.getAttribute('data-v');
    if (v === null) return td.textContent.trim().toLowerCase();
    var x = parseFloat(v);
    return isNaN(x) ? v : x;
  }
  document.querySelectorAll('table.sortable').forEach(function (table) {
    var heads = table.querySelectorAll('thead th');
    heads.forEach(function (th, col) {
      th.addEventListener('click', function () {
        var asc = th.getAttribute('aria-sort') !== 'ascending';
        heads.forEach(function (h) { h.removeAttribute('aria-sort'); });
        th.setAttribute('aria-sort', asc ? 'ascending' : 'descending');
        var body = table.tBodies[0];
        var rows = Array.prototype.slice.call(body.rows);
        rows.sort(function (a, b) {
          var x = cellValue(a.cells[col]), y = cellValue(b.cells[col]);
          if (typeof x !== typeof y) { x = String(x); y = String(y); }
          return (x < y ? -1 : x > y ? 1 : 0) * (asc ? 1 : -1);
        });
        rows.forEach(function (r) { body.appendChild(r); });
      });
    });
  });

  var stage = document.getElementById('ab-stage');
  if (!stage) return;
  var imgA = document.getElementById('ab-img-a'), imgB = document.getElementById('ab-img-b');
  var selA = document.getElementById('ab-a'), selB = document.getElementById('ab-b');
  var pos = document.getElementById('ab-pos'), zoom = document.getElementById('ab-zoom');
  var flip = document.getElementById('ab-flip'), caption = document.getElementById('ab-caption');
  var w0 = parseInt(stage.getAttribute('data-w'), 10), h0 = parseInt(stage.getAttribute('data-h'), 10);
  var showingB = true;
  function mode() { return document.querySelector('input[name=ab-mode]:checked').value; }
  function update() {
    imgA.src = selA.value; imgB.src = selB.value;
    var z = parseInt(zoom.value, 10);
    [imgA, imgB].forEach(function (i) { i.width = w0 * z; i.height = h0 * z; });
    stage.style.width = (w0 * z) + 'px'; stage.style.height = (h0 * z) + 'px';
    var a = selA.options[selA.selectedIndex].text, b = selB.options[selB.selectedIndex].text;
    if (mode() === 'slide') {
      pos.disabled = false; flip.disabled = true;
      imgB.style.visibility = 'visible';
      imgB.style.clipPath = 'inset(0 0 0 ' + pos.value + '%)';
      caption.textContent = 'left of ' + pos.value + ' %: A = ' + a + '; right: B = ' + b;
    } else {
      pos.disabled = true; flip.disabled = false;
      imgB.style.clipPath = 'none';
      imgB.style.visibility = showingB ? 'visible' : 'hidden';
      caption.textContent = 'showing ' + (showingB ? 'B = ' + b : 'A = ' + a) + ' (press the button or F to flip)';
    }
  }
  function toggle() { showingB = !showingB; update(); }
  [selA, selB, zoom].forEach(function (e) { e.addEventListener('change', update); });
  pos.addEventListener('input', update);
  document.querySelectorAll('input[name=ab-mode]').forEach(function (e) { e.addEventListener('change', update); });
  flip.addEventListener('click', toggle);
  document.addEventListener('keydown', function (e) {
    if ((e.key === 'f' || e.key === 'F') && mode() === 'flip' && e.target.tagName !== 'SELECT') toggle();
  });
  update();
})();
"""
