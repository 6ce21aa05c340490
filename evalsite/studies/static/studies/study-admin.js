// The study form: while the instructions are still a kind's starting text (or empty), choosing
// another kind brings that kind's text. Once edited, the text is the admin's and stays.
"use strict";

(function () {
  const defaults = JSON.parse(document.getElementById("kind-defaults").textContent);
  const kind = document.getElementById("id_kind");
  const instructions = document.getElementById("id_instructions");
  if (!kind || !instructions) return;
  const starting = new Set(Object.values(defaults).map((text) => text.trim()));
  kind.addEventListener("change", () => {
    const text = instructions.value.trim();
    if ((text === "" || starting.has(text)) && defaults[kind.value] !== undefined) {
      instructions.value = defaults[kind.value];
    }
  });
})();
