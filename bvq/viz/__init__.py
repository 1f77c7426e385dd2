"""Episodes you can watch: ``bvq render`` draws a simulated episode, a HIL run or a telemetry
log as a GIF or MP4. :mod:`scene` is what a frame holds, :mod:`sources` where frames come from,
:mod:`render` draws them (matplotlib, Agg), :mod:`encode` writes the file."""
