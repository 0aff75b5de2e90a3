% test_matlab_curve: lugre.Client and lugre.Subscriber against a lugred with CURVE: keys from
% certificate files (as `lugre keygen` writes them), as Z85 text, from LUGRE_SERVER_KEY and
% LUGRE_KEY; a key the daemon does not know, no keys at all, and half a pair refused.
ep = getenv('LUGRE_CURVE_SERVER');
cert = getenv('LUGRE_TEST_SERVER_CERT');
alice = getenv('LUGRE_TEST_KEY');
mallory = getenv('LUGRE_TEST_OTHER_KEY');

% ---- certificate files ---------------------------------------------------------------------
c = lugre.Client(ep, 'server_key', cert, 'key', alice);
h = c.hello();
assert(h.major == 1);
info = c.create('paper-fig4', struct(), 'stream', true, 'batch_samples', 10);
r = c.step(info.id, 0, 100, 1.5, 0);
assert(r.step_index == 100);
s = c.list();
assert(any([s.id] == info.id));

% the subscriber over CURVE, with the same keys
sub = lugre.Subscriber(ep, info.id, 'server_key', cert, 'key', alice);
r = c.step(info.id, 100, 100);
got = sub.read(0);
deadline = time() + 60;                  % the SUB socket's own handshake, not only ReadTrace
while sub.stats().batches == 0
  assert(time() < deadline, 'no stream message over CURVE');
  r = c.step(info.id, r.step_index, 10);
  part = sub.read(10);
  got.seq = [got.seq; part.seq];
end
part = sub.catch_up();
got.seq = [got.seq; part.seq];
assert(isequal(got.seq', 0:r.step_index - 1), 'the subscriber got %d samples', numel(got.seq));
step = r.step_index;
clear sub;

% ---- the server's key as Z85 text ----------------------------------------------------------
text = fileread(cert);
tok = regexp(text, 'public-key = "([^"]{40})"', 'tokens', 'once');
assert(~isempty(tok), 'no public-key in %s', cert);
c2 = lugre.Client(ep, 'server_key', tok{1}, 'key', alice);
g = c2.get(info.id);
assert(g.info.step_index == step);
clear c2;

% ---- from the environment, as the C tools ----------------------------------------------------
setenv('LUGRE_SERVER_KEY', cert);
setenv('LUGRE_KEY', alice);
c3 = lugre.Client(ep);
g = c3.get(info.id);
assert(g.info.step_index == step);
clear c3;
setenv('LUGRE_KEY', '');
expect_error(@() lugre.Client(ep), 'lugre:INVALID_ARGUMENT', 'CURVE');   % half a pair
setenv('LUGRE_SERVER_KEY', '');

% ---- refused: a key the daemon does not know, and no key at all: the client library sees the
% refused handshake and says so (not a timeout; the timeout is only a generous bound) --------
m = lugre.Client(ep, 'server_key', cert, 'key', mallory, 'timeout_ms', 10000, 'retries', 0);
expect_error(@() m.hello(), 'lugre:UNAUTHENTICATED');
p = lugre.Client(ep, 'timeout_ms', 10000, 'retries', 0);
expect_error(@() p.hello(), 'lugre:UNAUTHENTICATED');
clear m p;

% ---- bad key arguments, found before anything is sent --------------------------------------
expect_error(@() lugre.Client(ep, 'server_key', cert), 'lugre:INVALID_ARGUMENT', 'CURVE');
expect_error(@() lugre.Client(ep, 'key', alice), 'lugre:INVALID_ARGUMENT', 'CURVE');
bad = fullfile(getenv('LUGRE_TEST_TMP'), 'not-a-cert');
fid = fopen(bad, 'w');
fprintf(fid, 'curve\n    public-key = "short"\n');
fclose(fid);
e = expect_error(@() lugre.Client(ep, 'server_key', bad, 'key', alice), 'lugre:INVALID_ARGUMENT');
assert(~isempty(strfind(e.message, 'not-a-cert')), e.message);
expect_error(@() lugre.Client(ep, 'server_key', cert, 'key', fullfile(getenv('LUGRE_TEST_TMP'), ...
             'nobody')), 'lugre:IO');

c.destroy(info.id);
clear c;
assert(lugre_mex('handles') == 0);
printf('test_matlab_curve: ok\n');
