// web/program_pre.js, inside the compiled program (em++ --pre-js): under node, the files the
// program writes (--csv, --stats, --replay, --save, ...) go to the real disk when their names are
// relative (to the current directory) or under /tmp; elsewhere, and always in the browser, they go
// to emscripten's file system in memory, where the page reads them.
// (This runs before emscripten has set ENVIRONMENT_IS_NODE, so it asks node itself.)
if (typeof process === 'object' && process.versions && process.versions.node) {
  Module['preRun'] = (Module['preRun'] || []).concat(function () {
    FS.mkdir('/host');
    FS.mount(NODEFS, { root: '/' }, '/host');
    FS.chdir('/host' + process.cwd());
    FS.mount(NODEFS, { root: '/tmp' }, '/tmp');
  });
}
