% test_matlab_trace: the same requests through lugre.Client and through the C client
% (matlab_trace_ref, trace_ref.c: keep the two in step) give the same numbers, bit for bit:
% every Step's t, x, v, z, l, F, and the traces of the session and of its fork.
ep = getenv('LUGRE_SERVER');
ref = getenv('LUGRE_TRACE_REF');
out = fullfile(getenv('LUGRE_TEST_TMP'), 'trace_ref.bin');
[status, text] = system(sprintf('"%s" "%s" "%s"', ref, ep, out));
assert(status == 0, 'matlab_trace_ref failed: %s', text);
fid = fopen(out, 'r');
want = fread(fid, Inf, 'double');
fclose(fid);

c = lugre.Client(ep);
got = [];
% 1. a session with two overrides, dt 0.01, a ring of 1000 samples (the MEX sends 0.3 as
% 0.29999999999999999, the C program as 0.3: the same double)
info = c.create('paper-fig4', struct('sigma2', 0.3, 'Fs', 5.5), 'dt', 0.01, ...
                'ring_capacity', 1000);
sid = info.id;
% 2. 100 steps of one, with inputs each
step = 0;
for i = 0:99
  r = c.step(sid, step, 1, 0.5 + 0.125 * mod(i, 8), 0.25 * mod(i, 3) - 0.25);
  got = [got; r.t; r.x; r.v; r.z; r.l; r.F];
  step = r.step_index;
end
% 3. a parameter patch, 4. 200 steps in one request
c.configure(sid, struct('sigma1', 90));
r = c.step(sid, step, 200);
got = [got; r.t; r.x; r.v; r.z; r.l; r.F];
step = r.step_index;
% 5. inputs apart from a step, 6. 150 steps
c.set_inputs(sid, 2.0, 0.5);
r = c.step(sid, step, 150);
got = [got; r.t; r.x; r.v; r.z; r.l; r.F];
step = r.step_index;
% 7. a fork, stepped 100 with inputs
f = c.fork(sid, 'ref-fork');
r = c.step(f.id, step, 100, 1.0, 0.0);
got = [got; r.t; r.x; r.v; r.z; r.l; r.F];
% 8. both traces
for id = [sid f.id]
  tr = c.read_trace(id);
  m = [tr.seq tr.t tr.x tr.v tr.z tr.l tr.F tr.vp tr.u]';
  got = [got; numel(tr.t); m(:)];
end
c.destroy(f.id);
c.destroy(sid);

assert(numel(want) > 0);
assert(numel(got) == numel(want), '%d numbers here, %d from the C client', numel(got), ...
       numel(want));
same = typecast(got, 'uint64') == typecast(want, 'uint64');
first = find(~same, 1);
assert(isempty(first), 'number %d differs: %.17g here, %.17g from the C client', first, ...
       got(max(first, 1)), want(max(first, 1)));
printf('test_matlab_trace: %d numbers equal bit for bit\n', numel(got));
