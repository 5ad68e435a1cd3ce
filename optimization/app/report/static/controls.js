(function () {
  const frame = document.getElementById('scene');
  const slider = document.getElementById('time');
  const label = document.getElementById('time-label');
  const button = document.getElementById('play');
  function animator() {
    const w = frame.contentWindow;
    return (w && w.viewer && w.viewer.animator) ? w.viewer.animator : null;
  }
  button.addEventListener('click', function () {
    const a = animator();
    if (!a) return;
    if (a.playing) { a.pause(); return; }
    if (a.time >= a.duration - 1e-6) { a.reset(); }
    a.play();
  });
  slider.addEventListener('input', function () {
    const a = animator();
    if (!a) return;
    if (a.playing) a.pause();
    a.seek(parseFloat(slider.value));
    a.display_progress(parseFloat(slider.value));
  });
  setInterval(function () {
    const a = animator();
    if (!a || !a.duration) return;
    slider.max = a.duration;
    if (document.activeElement !== slider) slider.value = a.time;
    label.textContent = Number(a.time).toFixed(2) + ' / ' + a.duration.toFixed(2) + ' s';
    button.textContent = a.playing ? 'Pause' : 'Play';
  }, 100);
})();
