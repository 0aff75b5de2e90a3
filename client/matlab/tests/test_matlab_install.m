% test_matlab_install: the folder `cmake --install` lays out (PREFIX/share/lugre/matlab) works
% on its own: its MEX finds the installed liblugre-client through its $ORIGIN run path, not
% through the build tree.
prefix = getenv('LUGRE_TEST_PREFIX');
dir = fullfile(prefix, 'share', 'lugre', 'matlab');
mex = which('lugre_mex');
assert(strncmp(mex, dir, numel(dir)), 'lugre_mex comes from %s, not %s', mex, dir);
assert(exist(fullfile(dir, '+lugre', 'Client.m'), 'file') == 2);
assert(exist(fullfile(dir, '+lugre', 'Subscriber.m'), 'file') == 2);
assert(exist(fullfile(dir, 'examples', 'lugre_position.m'), 'file') == 2);
assert(exist(fullfile(dir, 'examples', 'live_plot.m'), 'file') == 2);
% the run path, as the linker wrote it
[status, out] = system(sprintf('readelf -d "%s"', mex));
if status == 0
  assert(~isempty(strfind(out, '$ORIGIN/')), 'no $ORIGIN run path: %s', out);
  assert(isempty(strfind(out, getenv('LUGRE_BUILD_DIR'))), 'the build tree in the run path');
end
c = lugre.Client(getenv('LUGRE_SERVER'));
info = c.create('paper-fig4');
r = c.step(info.id, 0, 100);
assert(r.step_index == 100 && r.t == 1);
c.destroy(info.id);
printf('test_matlab_install: ok (%s)\n', mex);
