"""Sweeps that outlive one process and one machine.

- `jobs`: one episode of a sweep cell (`EpisodeJob`), played in either world, and the JSON
  line it leaves (`execute`, `error_record`);
- `store`: DIR/episodes.jsonl, appended one flushed line per finished episode, read back with
  a torn last line ignored, and DIR/sweep.json, the grid the folder holds;
- `backends`: where jobs run: in this process, in a pool of worker processes, or on Ray;
- `engine`: which jobs are still to run, dispatch, progress on stderr;
- `summary`: the rows, tables, CSV and PNG, built from the lines alone.

Only `backends.RayBackend` imports ray, and only when it is used.
"""
