//! The page shell: inline CSS, the inline lightbox and the self-check script (no network, no
//! CDN). The self-check records broken images and script errors into `#selfcheck`'s data
//! attributes and shows a banner when anything failed; the browser test reads them back.

/// Inline style sheet.
pub const CSS: &str = r#"
:root { --ink: #1d2330; --muted: #5e6675; --line: #dde1e8; --bg: #f6f7f9; --accent: #0072b2;
        --bad: #c62828; --badbg: #fdecea; --ok: #2e7d32; }
* { box-sizing: border-box; }
body { margin: 0; font: 14px/1.45 "DejaVu Sans", "Helvetica Neue", Arial, sans-serif;
       color: var(--ink); background: var(--bg); }
header { background: #1d2330; color: #fff; padding: 18px 28px 14px; }
header h1 { margin: 0 0 4px; font-size: 22px; font-weight: 600; }
header .sub { color: #c5cad3; font-size: 13px; }
.badges { margin-top: 10px; }
.badge { display: inline-block; margin: 0 6px 4px 0; padding: 2px 9px; border-radius: 10px;
         background: #39414f; font-size: 12px; }
.badge.b-bad { background: var(--bad); }
.badge.b-good { background: var(--ok); }
nav { position: sticky; top: 0; z-index: 5; background: #fff; border-bottom: 1px solid var(--line);
      padding: 8px 28px; }
nav a { margin-right: 16px; color: var(--accent); text-decoration: none; font-weight: 600; }
main { padding: 8px 28px 40px; max-width: 1500px; }
section.top { background: #fff; border: 1px solid var(--line); border-radius: 6px;
              padding: 4px 20px 16px; margin: 18px 0; }
h2 { font-size: 19px; border-bottom: 2px solid var(--line); padding-bottom: 4px; }
h3 { font-size: 16px; margin: 18px 0 8px; }
table { border-collapse: collapse; margin: 6px 0 12px; background: #fff; font-size: 13px; }
th, td { border: 1px solid var(--line); padding: 4px 9px; text-align: right; vertical-align: top; }
th { background: #eef1f5; text-align: center; }
td:first-child, th:first-child { text-align: left; }
tr.empty td { color: #9aa1ad; }
tr.fail td { background: var(--badbg); }
.bad { color: var(--bad); font-weight: 700; }
.v { font-weight: 600; }
.ci, .paper, .na, .ns { color: var(--muted); font-size: 12px; }
.sig { color: var(--ink); font-size: 12px; font-weight: 600; }
.note { color: var(--muted); font-size: 13px; }
.warn { color: #a15c00; }
.alert { background: var(--badbg); border-left: 4px solid var(--bad); padding: 8px 14px; }
.ok-box { background: #edf7ee; border-left: 4px solid var(--ok); padding: 8px 14px; }
.plots { display: flex; flex-wrap: wrap; gap: 14px; }
.plot { margin: 0; background: #fff; border: 1px solid var(--line); padding: 6px; }
.plot img { width: 540px; height: auto; display: block; }
.plot figcaption { max-width: 540px; color: var(--muted); font-size: 12px; }
details.cat, details.config { margin: 6px 0; }
details > summary { cursor: pointer; font-weight: 600; padding: 3px 0; }
section.pair { border-top: 1px solid var(--line); padding-top: 4px; }
.row { display: flex; flex-wrap: wrap; align-items: flex-start; gap: 8px; margin: 6px 0; }
.rowlabel { width: 110px; font-size: 12px; color: var(--muted); padding-top: 4px; }
figure.cell { margin: 0; width: 136px; }
figure.cell img { width: 136px; height: auto; display: block; border: 1px solid var(--line);
                  background: #fff; }
figure.map img { image-rendering: pixelated; }
figure.cell.wide, figure.cell.wide img { width: 280px; }
figure.cell figcaption { font-size: 11px; color: var(--muted); line-height: 1.3; margin-top: 2px; }
.ph { width: 136px; height: 136px; border: 1px dashed #b8bec9; background: #fafafa;
      color: var(--muted); font-size: 11px; padding: 8px; overflow-wrap: anywhere;
      display: flex; flex-direction: column; justify-content: center; text-align: center; }
.legend span { display: inline-block; width: 12px; height: 12px; vertical-align: middle;
               margin: 0 4px 0 10px; border: 1px solid #999; }
p.info { font-size: 12px; color: var(--muted); margin: 2px 0 6px; }
dl.meta { display: grid; grid-template-columns: 180px 1fr; gap: 4px 12px; }
dl.meta dt { font-weight: 600; }
dl.meta dd { margin: 0; overflow-wrap: anywhere; }
code { font-size: 12px; }
#selfcheck { background: var(--bad); color: #fff; padding: 8px 28px; }
#lightbox { position: fixed; inset: 0; background: rgba(10, 12, 16, 0.88); z-index: 20;
            display: flex; flex-direction: column; align-items: center; justify-content: center;
            cursor: zoom-out; }
#lightbox img { max-width: 92vw; max-height: 84vh; image-rendering: pixelated; background: #fff; }
#lightbox p { color: #fff; margin-top: 10px; }
"#;

/// Runs first, in `<head>`, so it sees every load error.
pub const SELF_CHECK_JS: &str = r#"
(function () {
  var errors = [];
  window.addEventListener('error', function (e) {
    var t = e.target;
    if (t && t !== window && (t.src || t.href)) { errors.push('failed to load ' + (t.src || t.href)); }
    else { errors.push('script error: ' + e.message); }
  }, true);
  window.addEventListener('load', function () {
    var imgs = document.images, bad = [];
    for (var i = 0; i < imgs.length; i++) {
      if (!imgs[i].complete || imgs[i].naturalWidth === 0) { bad.push(imgs[i].getAttribute('src')); }
    }
    var el = document.getElementById('selfcheck');
    el.setAttribute('data-images', String(imgs.length));
    el.setAttribute('data-broken', String(bad.length));
    el.setAttribute('data-errors', String(errors.length));
    el.setAttribute('data-status', (bad.length || errors.length) ? 'fail' : 'ok');
    if (bad.length || errors.length) {
      el.textContent = 'This page has ' + bad.length + ' broken image(s) and ' + errors.length +
        ' error(s): ' + bad.concat(errors).join(', ');
      el.hidden = false;
    }
  });
})();
"#;

/// Click a thumbnail to see the full image; click or Escape to close. Without JavaScript the
/// links simply open the image.
pub const LIGHTBOX_JS: &str = r#"
(function () {
  var box = null;
  function close() { if (box) { box.remove(); box = null; } }
  document.addEventListener('click', function (e) {
    var a = e.target.closest ? e.target.closest('a.zoom') : null;
    if (a) {
      e.preventDefault();
      close();
      box = document.createElement('div');
      box.id = 'lightbox';
      var img = document.createElement('img');
      img.src = a.getAttribute('href');
      img.alt = a.getAttribute('title') || '';
      var cap = document.createElement('p');
      cap.textContent = a.getAttribute('title') || '';
      box.appendChild(img);
      box.appendChild(cap);
      document.body.appendChild(box);
      return;
    }
    if (box && box.contains(e.target)) { close(); }
  });
  document.addEventListener('keydown', function (e) { if (e.key === 'Escape') { close(); } });
})();
"#;

/// The whole page around `body` (already escaped HTML).
pub fn page(title: &str, header: &str, nav: &[(&str, &str)], body: &str) -> String {
    let mut links = String::new();
    for (id, label) in nav {
        links.push_str(&format!(
            "<a href=\"#{}\">{}</a>",
            crate::html::esc(id),
            crate::html::esc(label)
        ));
    }
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\" />\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\" />\n\
         <title>{}</title>\n<script>{SELF_CHECK_JS}</script>\n<style>{CSS}</style>\n</head>\n\
         <body>\n<div id=\"selfcheck\" data-status=\"pending\" hidden=\"hidden\"></div>\n\
         <header>{header}</header>\n<nav>{links}</nav>\n<main>\n{body}</main>\n\
         <script>{LIGHTBOX_JS}</script>\n</body>\n</html>\n",
        crate::html::esc(title)
    )
}
