// web/program_wrap_start.js and program_wrap_end.js wrap what em++ makes of a program (its
// JavaScript, with the WebAssembly inside it as base64: -sSINGLE_FILE) in one function, so that the
// same file does three things:
//  - under node (`node web/ppo_cartpole.js --seed 1 --quiet`) it runs the program, as the native one;
//  - in a Web Worker it runs the program with the arguments the page gives in self.ppoModule;
//  - in the page (<script src="ppo_cartpole.js">) it runs nothing and only hands the page this
//    function, whose text the page gives to a worker. A page opened from a file (file://) may not
//    start a worker from another file, nor read one, but it may load a script and start a worker
//    from text it holds (a Blob).
(function ppoProgram() {
  if (typeof window === 'object' && typeof document === 'object') {
    var name = document.currentScript.src.split('/').pop().replace(/\.js$/, '');
    (window.ppoPrograms = window.ppoPrograms || {})[name] = ppoProgram;
    return;
  }
  // What emscripten's code calls Module: the worker's settings, or {} under node.
  var Module = typeof self === 'object' && self.ppoModule ? self.ppoModule : undefined;
