function res = lugre_position(target, varargin)
% LUGRE_POSITION  Position control of the capsule through the external force u, with the
% pulling end at rest (vp = 0): the controller of the C program lugre-position, in Octave or
% MATLAB, over lugre.Client.
%
%   res = lugre_position(0.1)
%   res = lugre_position(0.1, 'compensation', false, 'duration', 10)
%
%   u = kp (b target - x) + ki int(e) - kd v - k l [+ F_hat]        e = target - x
%
% A PID tuned for the bare mass m with a triple pole at -omega (kd = 3 m omega,
% kp = 3 m omega^2, ki = m omega^3, set-point weight b = 0), the spring force k l read from the
% state and cancelled, and F_hat the friction estimate of the LuGre observer of Canudas de Wit,
% Olsson, Astrom and Lischinsky (1995), fed with x and v only (no sensor gives z):
%
%   z_hat' = v - sigma0 |v| / g(v) z_hat - L (x - target)
%   F_hat  = sigma0 z_hat + sigma1(v) z_hat' + sigma2 v
%
% integrated exactly over each step with v the mean velocity over the step. Without
% compensation the PID hunts (stick-slip around the target); with it, it settles.
%
% Options (name, value): compensation (default true), omega (default 7 rad/s), kp, ki, kd,
% setpoint_weight, observer_gain, band (settling band on |e|, default 1e-3 m), preset
% (default 'canudas1995'), dt (default 0.001 s), duration (default 20 s), endpoint (default
% $LUGRE_SERVER), client (a lugre.Client to use instead), destroy (default false: the session
% stays, for read_trace or a look with `lugre monitor`).
%
% res: target, compensation, final_error (x - target at the end), settled, settling_time
% (from the first sample to the start of the stay in the band that lasted to the end; NaN
% when the last sample is outside), max_error_after_entry, breakaways, cycles,
% friction_estimate, gains, session (its id), samples, and the trace t, x, v, u (columns).

  o = struct('compensation', true, 'omega', 7, 'kp', NaN, 'ki', NaN, 'kd', NaN, ...
             'setpoint_weight', NaN, 'observer_gain', NaN, 'band', NaN, ...
             'preset', 'canudas1995', 'dt', 0.001, 'duration', 20, 'endpoint', '', ...
             'client', [], 'destroy', false);
  if mod(numel(varargin), 2)
    error('lugre:INVALID_ARGUMENT', 'lugre_position: options come in name, value pairs');
  end
  for i = 1:2:numel(varargin)
    name = varargin{i};
    if ~ischar(name) || ~isfield(o, name)
      error('lugre:INVALID_ARGUMENT', 'lugre_position: unknown option %s', num2str(name));
    end
    o.(name) = varargin{i + 1};
  end
  c = o.client;
  if isempty(c)
    c = lugre.Client(o.endpoint);
  end

  % the pulling end and the actuator start at rest whatever the preset says
  info = c.create(o.preset, struct('vp', 0, 'u', 0), 'dt', o.dt, 'stream', true, ...
                  'label', 'lugre_position.m');
  d = c.get(info.id);
  p = d.params;

  g = struct('kd', 3 * p.m * o.omega, 'kp', 3 * p.m * o.omega * o.omega, ...
             'ki', p.m * o.omega * o.omega * o.omega, 'b', 0, 'L', o.omega / 70, 'band', 1e-3);
  over = {'kp', 'kp'; 'ki', 'ki'; 'kd', 'kd'; 'setpoint_weight', 'b'; ...
          'observer_gain', 'L'; 'band', 'band'};
  for i = 1:size(over, 1)
    if ~isnan(o.(over{i, 1}))
      g.(over{i, 2}) = o.(over{i, 1});
    end
  end

  % the law's state
  integ = 0; t_prev = NaN; t0 = NaN; t_settled = NaN; f_hat = 0; e = NaN;
  z_hat = 0; x_prev = NaN;
  max_error = 0; entered = false;

  n_max = round(o.duration / o.dt) + 1;
  T = zeros(n_max, 1); X = T; V = T; U = T;
  % the first sample: the session as created
  m = struct('t', d.info.t, 'x', d.state.x, 'v', d.state.v, 'l', d.state.l);
  step = d.info.step_index;
  eps_t = 1e-9 * d.info.dt;
  metrics = d.metrics;
  n = 0;
  while true
    % ---- decide (position_law_step) ----
    if isnan(t_prev)
      h = 0;
    else
      h = m.t - t_prev;
    end
    if isnan(t0)
      t0 = m.t;
    end
    t_prev = m.t;
    e = target - m.x;
    integ = integ + e * h;
    if abs(e) <= g.band
      if isnan(t_settled)
        t_settled = m.t;
      end
    else
      t_settled = NaN;
    end
    u = g.kp * (g.b * target - m.x) + g.ki * integ - g.kd * m.v - p.k * m.l;
    % the observer's error is x - target, the opposite sign of the PID's
    eo = -e;
    if ~isnan(x_prev) && h > 0
      vbar = (m.x - x_prev) / h;
      w = vbar - g.L * eo;
      a = s_rate(p, vbar);
      ah = a * h;
      if ah > 1e-8
        zss = w / a;
        z_hat = zss + (z_hat - zss) * exp(-ah);
      else
        z_hat = z_hat + h * (w - a * z_hat);
      end
    end
    x_prev = m.x;
    zdot = m.v - s_rate(p, m.v) * z_hat - g.L * eo;
    fh = p.sigma0 * z_hat + s_sigma1(p, m.v) * zdot + p.sigma2 * m.v;
    if o.compensation
      f_hat = fh;
    else
      f_hat = 0;
    end
    u = u + f_hat;
    if abs(e) <= g.band
      entered = true;
    end
    if entered && abs(e) > max_error
      max_error = abs(e);
    end
    n = n + 1;
    T(n) = m.t; X(n) = m.x; V(n) = m.v; U(n) = u;
    % the law sees the last sample too, but what it decides there is not applied
    if m.t >= o.duration - eps_t
      break;
    end
    % ---- one step with the inputs decided (one step of delay) ----
    r = c.step(info.id, step, 1, 0, u);
    m = struct('t', r.t, 'x', r.x, 'v', r.v, 'l', r.l);
    step = r.step_index;
    metrics = r.metrics;
  end

  if isnan(t_settled)
    st = NaN;
  else
    st = t_settled - t0;
  end
  res = struct('target', target, 'compensation', logical(o.compensation), ...
               'final_error', -e, 'settled', ~isnan(st), 'settling_time', st, ...
               'max_error_after_entry', max_error, 'breakaways', metrics.breakaways, ...
               'cycles', metrics.cycles, 'friction_estimate', f_hat, 'gains', g, ...
               'session', info.id, 'samples', n);
  if ~entered
    res.max_error_after_entry = NaN;
  end
  res.t = T(1:n); res.x = X(1:n); res.v = V(1:n); res.u = U(1:n);
  if o.destroy
    c.destroy(info.id);
  end
end

function g = s_g(p, v)
  % the Stribeck curve of the law in force: Fc for Dahl
  if strcmp(p.law, 'dahl')
    g = p.Fc;
  else
    g = p.Fc + (p.Fs - p.Fc) * exp(-(abs(v / p.vs) ^ p.alpha));
  end
end

function a = s_rate(p, v)
  a = p.sigma0 * abs(v) / s_g(p, v);
end

function s = s_sigma1(p, v)
  % the micro damping sigma1(v), constant when vd = 0
  if p.vd > 0
    s = p.sigma1 * exp(-(v / p.vd) * (v / p.vd));
  else
    s = p.sigma1;
  end
end
