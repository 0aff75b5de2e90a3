function bench_matlab_step(ep, n)
% BENCH_MATLAB_STEP  The Octave side of bench_matlab: n Step round trips (count 1, inputs set
% in the request) through lugre.Client, and n through the MEX alone (lugre_mex('step', ...),
% what lugre.Client.step calls), each timed with tic/toc after 200 untimed ones, on a fresh
% paper-fig4 session each. Prints one line: OCTAVE and, for the client and for the MEX, the
% median, the 99th percentile and the mean (loop time / n) of a round trip in seconds.
  c = lugre.Client(ep);
  h = lugre_mex('client_new', ep, struct());   % a connection of the MEX's own, no classdef
  out = zeros(1, 6);
  for mode = 1:2
    info = c.create('paper-fig4');
    step = 0;
    for i = 1:200
      if mode == 1
        r = c.step(info.id, step, 1, 2, 0);
      else
        r = lugre_mex('step', h, info.id, step, 1, 2, 0);
      end
      step = r.step_index;
    end
    dt = zeros(n, 1);
    t_all = tic;
    if mode == 1
      for i = 1:n
        t0 = tic;
        r = c.step(info.id, step, 1, 2, 0);
        dt(i) = toc(t0);
        step = r.step_index;
      end
    else
      for i = 1:n
        t0 = tic;
        r = lugre_mex('step', h, info.id, step, 1, 2, 0);
        dt(i) = toc(t0);
        step = r.step_index;
      end
    end
    mean_s = toc(t_all) / n;
    dt = sort(dt);
    out(3 * mode - 2:3 * mode) = [dt(round(0.5 * (n - 1)) + 1), dt(round(0.99 * (n - 1)) + 1), ...
                                 mean_s];
    c.destroy(info.id);
  end
  lugre_mex('client_close', h);
  printf('OCTAVE %.9g %.9g %.9g %.9g %.9g %.9g\n', out);
end
