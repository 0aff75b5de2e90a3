function r = live_plot(id, varargin)
% LIVE_PLOT  Plots a session's trace live as the daemon streams it: position x and friction F
% over time, redrawn after every read. The session must stream (created with 'stream', true).
%
%   live_plot(id)                          % $LUGRE_SERVER, until the figure is closed
%   live_plot(id, 'seconds', 10, 'endpoint', 'tcp://127.0.0.1:5555')
%   live_plot(id, 't_end', 3)              % until the session's sample at t = 3 s
%
% Options (name, value): endpoint (the daemon's request endpoint, default $LUGRE_SERVER),
% seconds (stop after this long, default Inf: until the figure is closed), t_end (stop after
% the sample at this simulated time, default Inf), period_ms (the
% longest wait of one read, default 100), window (seconds of simulated time shown, default
% 20), and the key options of lugre.Subscriber (server_key, key).
%
% r: what was plotted last (columns t, x, F of the window), samples (how many came in all) and
% lost (samples of gaps the ring no longer held).
  o = struct('endpoint', '', 'seconds', Inf, 't_end', Inf, 'period_ms', 100, 'window', 20, ...
             'server_key', '', 'key', '');
  for i = 1:2:numel(varargin)
    o.(varargin{i}) = varargin{i + 1};
  end
  s = lugre.Subscriber(o.endpoint, id, 'server_key', o.server_key, 'key', o.key);
  fig = figure('Name', sprintf('lugred session %d', id));
  ax1 = subplot(2, 1, 1);
  hx = plot(ax1, NaN, NaN);
  ylabel(ax1, 'x [m]');
  ax2 = subplot(2, 1, 2);
  hf = plot(ax2, NaN, NaN);
  ylabel(ax2, 'F [N]');
  xlabel(ax2, 't [s]');
  t = []; x = []; F = [];
  n = 0; lost = 0;
  t_start = tic;
  while ishandle(fig) && toc(t_start) < o.seconds
    b = s.read(o.period_ms);
    n = n + numel(b.t);
    lost = lost + b.lost;
    if isempty(b.t)
      continue;
    end
    t = [t; b.t]; x = [x; b.x]; F = [F; b.F];
    keep = t >= t(end) - o.window;     % the last `window` seconds
    t = t(keep); x = x(keep); F = F(keep);
    set(hx, 'XData', t, 'YData', x);
    set(hf, 'XData', t, 'YData', F);
    drawnow;
    if t(end) >= o.t_end - 1e-9
      break;
    end
  end
  r = struct('t', t, 'x', x, 'F', F, 'samples', n, 'lost', lost);
end
