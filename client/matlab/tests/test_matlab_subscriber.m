% test_matlab_subscriber: lugre.Subscriber delivers a streaming session's samples in order,
% each once, the ones the stream did not bring filled from the ring (a late start), and
% counts as lost those the ring no longer holds.
ep = getenv('LUGRE_SERVER');
c = lugre.Client(ep);
cols = {'seq', 't', 'x', 'v', 'z', 'l', 'F', 'vp', 'u'};

% ---- a session stepped before and while it is followed ------------------------------------
info = c.create('paper-fig4', struct(), 'stream', true, 'batch_samples', 10, ...
                'ring_capacity', 5000);
r = c.step(info.id, 0, 300);             % before the subscriber: filled from the ring
s = lugre.Subscriber(ep, info.id);
got = struct();
for k = 1:numel(cols)
  got.(cols{k}) = zeros(0, 1);
end
step = r.step_index;
for i = 1:140
  r = c.step(info.id, step, 5, 1 + mod(i, 3), 0);
  step = r.step_index;
  part = s.read(0);
  for k = 1:numel(cols)
    got.(cols{k}) = [got.(cols{k}); part.(cols{k})];
  end
  assert(part.lost == 0);
end
% the rest: what the stream still brings, then the ring up to its end
deadline = time() + 60;
while numel(got.seq) < 1000 && time() < deadline
  part = s.read(100);
  for k = 1:numel(cols)
    got.(cols{k}) = [got.(cols{k}); part.(cols{k})];
  end
end
part = s.catch_up();
for k = 1:numel(cols)
  got.(cols{k}) = [got.(cols{k}); part.(cols{k})];
end
assert(numel(got.seq) == 1000, '%d samples', numel(got.seq));
assert(isequal(got.seq', 0:999), 'not in order, each once');
tr = read_all(c, info.id);
for k = 1:numel(cols)
  assert(isequal(typecast(got.(cols{k}), 'uint64'), typecast(tr.(cols{k}), 'uint64')), ...
         'column %s differs from read_trace', cols{k});
end
st = s.stats();
assert(st.delivered == 1000 && st.lost == 0 && st.next_seq == 1000);
assert(st.filled >= 1, 'the first 300 samples came before the subscription: filled %d', st.filled);
printf('stream: 1000 samples in order, %d batches, %d filled from the ring\n', st.batches, ...
       st.filled);
r = s.read(0);
assert(isempty(r.t) && r.lost == 0, 'a second read gives nothing new');
clear s;

% ---- the stream endpoint given, not asked for ----------------------------------------------
s = lugre.Subscriber(ep, info.id, 'stream', getenv('LUGRE_PUB'), 'from_seq', 990);
r = s.catch_up();
assert(isequal(r.seq', 990:999));
clear s;

% ---- a ring too small for a late start: the samples it lost are counted --------------------
small = c.create('paper-fig4', struct(), 'stream', true, 'ring_capacity', 100);
c.step(small.id, 0, 500);
s = lugre.Subscriber(ep, small.id);
r = s.catch_up();
% (the daemon may keep a few more than asked: its ring has a least size)
assert(r.lost > 0 && isequal(r.seq', r.lost:499), 'lost %d, %d samples from %d', r.lost, ...
       numel(r.seq), r.seq(1));
clear s;

% ---- errors --------------------------------------------------------------------------------
expect_error(@() lugre.Subscriber(ep), 'lugre:INVALID_ARGUMENT');
expect_error(@() lugre.Subscriber(ep, info.id, 'colour', 'red'), 'lugre:INVALID_ARGUMENT');
expect_error(@() lugre.Subscriber('tcp://127.0.0.1:1', 1, 'timeout_ms', 100, 'retries', 0), ...
             'lugre:TIMEOUT');
s = lugre.Subscriber(ep, info.id);
s.close();
expect_error(@() s.read(0), 'lugre:CLOSED');
c.destroy(info.id);
c.destroy(small.id);
clear s c;
assert(lugre_mex('handles') == 0, 'a handle was not freed');
printf('test_matlab_subscriber: ok\n');
