% test_matlab_position: the example controller lugre_position.m reaches its target with
% friction compensation, hunts without it, and computes what the C controller lugre-position
% computes: the two sessions' traces (every input u the laws decided, every state the daemon
% integrated) are equal bit for bit.
ep = getenv('LUGRE_SERVER');
c = lugre.Client(ep);
on = lugre_position(0.1, 'duration', 5, 'client', c);
assert(on.settled, 'lugre_position did not settle: final error %g', on.final_error);
assert(abs(on.final_error) <= 1e-3 && on.settling_time > 0 && on.settling_time < 5);
assert(on.samples == 5001 && numel(on.t) == 5001 && on.t(end) == 5);
printf('with compensation: final error %.3e m, settled after %.4g s, %d breakaways\n', ...
       on.final_error, on.settling_time, on.breakaways);

% without compensation the PID hunts: in 20 s it breaks away again and ends off the band
off = lugre_position(0.1, 'duration', 20, 'compensation', false, 'client', c);
assert(~off.settled && off.breakaways > on.breakaways, ...
       'without compensation: settled %d, %d breakaways', off.settled, off.breakaways);
printf('without: final error %.3e m, %d breakaways\n', off.final_error, off.breakaways);

% the C controller, the same settings, its session kept
[status, out] = system(sprintf('"%s" --server "%s" --target 0.1 --duration 5 --keep --json', ...
                               getenv('LUGRE_POSITION'), ep));
assert(status == 0, 'lugre-position failed: %s', out);
tok = regexp(out, '"session":\s*(\d+)', 'tokens', 'once');
if isempty(tok)
  tok = regexp(out, '"id":\s*(\d+)', 'tokens', 'once');
end
assert(~isempty(tok), 'no session id in: %s', out);
cid = str2double(tok{1});
mine = read_all(c, on.session);
theirs = read_all(c, cid);
assert(isequal(mine.seq, theirs.seq), 'the rings hold other samples');
cols = {'t', 'x', 'v', 'z', 'l', 'F', 'vp', 'u'};
for k = 1:numel(cols)
  a = mine.(cols{k});
  b = theirs.(cols{k});
  bad = find(typecast(a, 'uint64') ~= typecast(b, 'uint64'), 1);
  assert(isempty(bad), '%s differs at sample %d: %.17g here, %.17g from lugre-position', ...
         cols{k}, mine.seq(max(bad, 1)), a(max(bad, 1)), b(max(bad, 1)));
end
printf('test_matlab_position: %d samples equal to lugre-position''s bit for bit\n', numel(mine.t));
c.destroy(cid);
c.destroy(on.session);
c.destroy(off.session);
