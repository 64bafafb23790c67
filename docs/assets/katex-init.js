// Renders the equations of every page with KaTeX (pymdownx.arithmatex, generic mode, wraps
// them in \( \) and \[ \]); document$ re-runs it after instant navigation.
(function () {
  function render(root) {
    if (typeof renderMathInElement !== "function") { return; }
    root.querySelectorAll(".arithmatex").forEach(function (el) {
      renderMathInElement(el, {
        delimiters: [
          { left: "\\(", right: "\\)", display: false },
          { left: "\\[", right: "\\]", display: true }
        ],
        throwOnError: false
      });
    });
  }
  if (typeof document$ !== "undefined") {
    document$.subscribe(function () { render(document.body); });
  } else {
    document.addEventListener("DOMContentLoaded", function () { render(document.body); });
  }
})();
