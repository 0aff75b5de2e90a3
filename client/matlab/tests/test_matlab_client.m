% test_matlab_client: every call of lugre.Client against a lugred on loopback
% ($LUGRE_SERVER), the errors and their identifiers, and the MEX's handles freed.
ep = getenv('LUGRE_SERVER');
assert(~isempty(ep), 'LUGRE_SERVER is not set');
c = lugre.Client();                       % from LUGRE_SERVER
assert(strcmp(c.endpoint, ep));

h = c.hello();
assert(h.major == 1 && h.minor >= 1, 'protocol %d.%d', h.major, h.minor);
assert(strncmp(h.server, 'lugred', 6), h.server);
assert(h.limits.max_steps_per_request > 0);

% ---- create, step --------------------------------------------------------------------------
info = c.create('paper-fig4', struct('sigma2', 0.4, 'law', 'lugre'), 'dt', 0.01, ...
                'label', 'octave-test', 'stream', true, 'ring_capacity', 5000);
assert(info.id > 0 && info.step_index == 0 && info.t == 0);
assert(strcmp(info.label, 'octave-test') && strcmp(info.preset, 'paper-fig4'));
assert(strcmp(info.mode, 'lockstep') && info.dt == 0.01);
r = c.step(info.id, 0, 10);
assert(r.step_index == 10 && abs(r.t - 0.1) < 1e-12);
for f = {'step_index', 't', 'x', 'v', 'z', 'l', 'F', 'vp', 'u', 'spring', 'events', 'metrics'}
  assert(isfield(r, f{1}), 'step result has no %s', f{1});
end
assert(r.vp == 2 && r.u == 0);             % the preset's inputs
r = c.step(info.id, r.step_index, 5, 1.5, 0.25);
assert(r.step_index == 15 && r.vp == 1.5 && r.u == 0.25);
r = c.step(info.id, r.step_index, 1, 1.0); % u defaults to 0
assert(r.vp == 1 && r.u == 0);
r = c.step(info.id, r.step_index);          % count defaults to 1
assert(r.step_index == 17);
% stick-slip: paper-fig4 slips within a few seconds; the events come with the steps
r = c.step(info.id, r.step_index, 500, 2, 0);
assert(r.metrics.breakaways >= 1, 'no breakaway in 5 s');
assert(iscell(r.events.kind) && numel(r.events.t) == numel(r.events.kind));

% a stale expected_step: FAILED_PRECONDITION, the session's step in the message
e = expect_error(@() c.step(info.id, 3, 1), 'lugre:FAILED_PRECONDITION', '^step: .*517');
assert(~isempty(strfind(e.message, 'expected_step')), e.message);

% ---- configure, set_inputs, get ------------------------------------------------------------
k = c.configure(info.id, struct('sigma2', 0.5));
assert(k.config_version == 2 && k.effective_step == 518, "%d %d", k.config_version, k.effective_step);
expect_error(@() c.configure(info.id, struct('no_such_param', 1)), 'lugre:NOT_FOUND', ...
             'no_such_param');
expect_error(@() c.configure(info.id, struct('m', -1)), 'lugre:INVALID_ARGUMENT', 'params.m');
expect_error(@() c.configure(info.id, struct()), 'lugre:INVALID_ARGUMENT');
eff = c.set_inputs(info.id, 0.5, 0.1);
assert(eff == 518, "%d", eff);
g = c.get(info.id);                      % the patch and the inputs wait for the next step
assert(g.info.step_index == 517 && g.params.sigma2 == 0.4 && strcmp(g.params.law, 'lugre'));
assert(g.inputs.vp == 2 && g.state.x == r.x && g.outputs.F == r.F);
assert(strcmp(g.solver.method, 'bdf') && g.solver.dt == 0.01);
assert(g.counters.next_seq == 517 && g.info.config_version == 2);
r = c.step(info.id, 517, 3);
assert(r.vp == 0.5 && r.u == 0.1 && r.config_version == 2);
g = c.get(info.id);
assert(g.info.step_index == 520 && g.params.sigma2 == 0.5 && g.inputs.u == 0.1);
assert(g.state.x == r.x && g.state.v == r.v && g.state.z == r.z && g.state.l == r.l);

% ---- list, stats ---------------------------------------------------------------------------
info2 = c.create('canudas1995');
s = c.list();
assert(isstruct(s) && numel(s) >= 2);
assert(any([s.id] == info.id) && any([s.id] == info2.id));
st = c.stats();
assert(st.sessions >= 2 && st.steps >= 520 && st.requests > 0 && st.uptime_s >= 0);

% ---- read_trace ----------------------------------------------------------------------------
tr = c.read_trace(info.id);
assert(numel(tr.t) == 520 && tr.first_seq == 0 && tr.lost == 0 && tr.next_seq == 520);
assert(all(diff(tr.seq) == 1) && iscolumn(tr.x));
assert(tr.x(end) == r.x && tr.F(end) == r.F && tr.vp(end) == 0.5);
tr = c.read_trace(info.id, 510, 4);
assert(isequal(tr.seq', 510:513));

% ---- snapshot, restore, fork: each continues bit for bit as the source does ----------------
snap = c.snapshot(info.id);
assert(isa(snap.data, 'uint8') && numel(snap.data) > 0 && snap.step_index == 520);
f1 = c.restore(snap);                    % a new session
assert(f1.id ~= info.id && f1.step_index == 520);
f2 = c.fork(info.id, 'the-fork');
assert(strcmp(f2.label, 'the-fork') && f2.step_index == 520);
a = c.step(f1.id, 520, 200, 1.2, 0);
b = c.step(f2.id, 520, 200, 1.2, 0);
assert(isequal([a.x a.v a.z a.l a.F], [b.x b.v b.z b.l b.F]), 'two forks of one moment differ');
% restore into an existing session overwrites it
ri = c.restore(snap.data, info2.id);
assert(ri.id == info2.id && ri.step_index == 520);
expect_error(@() c.restore(uint8([1 2 3])), 'lugre:INVALID_ARGUMENT');
expect_error(@() c.restore('not bytes'), 'lugre:INVALID_ARGUMENT');

% ---- reset, run, stop ----------------------------------------------------------------------
ri = c.reset(info2.id);
assert(ri.step_index == 0 && ri.t == 0);
rr = c.run(info2.id, 0.5);
assert(rr.target_step == 50);
deadline = time() + 60;
while true                               % a state with a generous deadline, not a clock race
  g = c.get(info2.id);
  if ~g.info.running
    break;
  end
  assert(time() < deadline, 'the run did not end');
  pause(0.01);
end
assert(g.info.step_index == 50);
c.stop(info2.id);                        % stopping an idle session is no error

% ---- destroy -------------------------------------------------------------------------------
for id = [info.id info2.id f1.id f2.id]
  c.destroy(id);
end
e = expect_error(@() c.get(info.id), 'lugre:NOT_FOUND', 'no session');
assert(strncmp(e.message, 'get: no session', 15), 'the message as the daemon wrote it: %s', ...
       e.message);
expect_error(@() c.destroy(info.id), 'lugre:NOT_FOUND');
expect_error(@() c.step(info.id, 0, 1), 'lugre:NOT_FOUND');

% ---- errors found before anything is sent --------------------------------------------------
expect_error(@() c.create('no-such-preset'), 'lugre:NOT_FOUND');
expect_error(@() c.create('paper-fig4', struct('m', 'heavy')), 'lugre:INVALID_ARGUMENT');
expect_error(@() c.create('paper-fig4', struct(), 'method', 'euler'), 'lugre:INVALID_ARGUMENT', ...
             'euler');
expect_error(@() c.create('paper-fig4', struct(), 'colour', 'red'), 'lugre:INVALID_ARGUMENT', ...
             'colour');
expect_error(@() c.step(-1, 0, 1), 'lugre:INVALID_ARGUMENT', 'session id');
expect_error(@() c.step(1.5, 0, 1), 'lugre:INVALID_ARGUMENT');
expect_error(@() c.step('one', 0, 1), 'lugre:INVALID_ARGUMENT');
expect_error(@() c.step(1, 0, 1, [1 2], 0), 'lugre:INVALID_ARGUMENT', 'vp');
expect_error(@() c.set_inputs(1, 'fast'), 'lugre:INVALID_ARGUMENT', 'vp');
expect_error(@() lugre_mex('no_such_command'), 'lugre:INVALID_ARGUMENT');
expect_error(@() lugre.Client(ep, 'timeout_ms', 0), 'lugre:INVALID_ARGUMENT', 'timeout_ms');
expect_error(@() lugre.Client(ep, 'retries', -1), 'lugre:INVALID_ARGUMENT', 'retries');
expect_error(@() lugre.Client(ep, 'timeout_ms', 1e20), 'lugre:INVALID_ARGUMENT', 'timeout_ms');
% what only the daemon can judge comes back as its error, the session unharmed
s1 = c.create('paper-fig4');
expect_error(@() c.step(s1.id, 0, 1, NaN, 0), 'lugre:INVALID_ARGUMENT');
expect_error(@() c.step(s1.id, 0, 0), 'lugre:INVALID_ARGUMENT');
expect_error(@() c.create('paper-fig4', struct(), 'dt', -1), 'lugre:INVALID_ARGUMENT');
r1 = c.step(s1.id, 0, 1);
assert(r1.step_index == 1);
c.destroy(s1.id);
expect_error(@() lugre.Client('not an endpoint'), 'lugre:INVALID_ARGUMENT', 'endpoint');
expect_error(@() lugre.Client(ep, 'server_key', 'x'), 'lugre:INVALID_ARGUMENT', 'CURVE');

% ---- a daemon that does not answer: TIMEOUT after every attempt ----------------------------
k0 = c.counters();
dead = lugre.Client('tcp://127.0.0.1:1', 'timeout_ms', 100, 'retries', 1);
expect_error(@() dead.hello(), 'lugre:TIMEOUT');
kd = dead.counters();
assert(kd.attempts == 2 && kd.timeouts == 1);

% ---- handles: closed is closed, and every one is freed -------------------------------------
n = lugre_mex('handles');
assert(n == 2, '%d handles', n);
dead.close();
expect_error(@() dead.hello(), 'lugre:CLOSED');
dead.close();                            % twice is no error
clear dead;
assert(lugre_mex('handles') == 1);
c2 = lugre.Client(ep);
assert(lugre_mex('handles') == 2);
clear c2;                                % the last reference: delete closes it
assert(lugre_mex('handles') == 1);
clear c;
assert(lugre_mex('handles') == 0);
printf('test_matlab_client: ok\n');
