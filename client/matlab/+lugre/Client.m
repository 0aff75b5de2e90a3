classdef Client < handle
  % lugre.Client: one connection to a lugred daemon's request endpoint.
  %
  %   c = lugre.Client()                      % $LUGRE_SERVER, else tcp://127.0.0.1:5555
  %   c = lugre.Client('tcp://127.0.0.1:5555')
  %   c = lugre.Client(ep, 'server_key', 'server.pub', 'key', 'alice')   % CURVE
  %
  % Options (name, value): server_key (the daemon's certificate file or its 40-character Z85
  % key), key (NAME of a pair written by `lugre keygen NAME`: reads NAME_secret), timeout_ms
  % (wait for one reply, default 5000), retries (resends after a timeout, default 3; the same
  % request, so applied once), first_timeout_ms and first_retries (caps of the first call
  % only; 0: as the others), name (the client's name in Hello). Without server_key and key,
  % LUGRE_SERVER_KEY and LUGRE_KEY are read, as the C tools do; neither: no CURVE.
  %
  % Every call raises an error with the identifier lugre:CODE on failure: the daemon's error
  % code (lugre:NOT_FOUND, lugre:INVALID_ARGUMENT, lugre:FAILED_PRECONDITION, ...) with its
  % message, or lugre:TIMEOUT (no reply after every attempt), lugre:PROTOCOL, lugre:CLOSED.
  %
  % Step indices, sequence numbers and ids are doubles (exact below 2^53).
  % The calls mirror the Python client (lugre_client.Client); see docs/matlab.md.

  properties (SetAccess = private)
    endpoint = ''  % the request endpoint this client connects to
  end

  properties (Access = private)
    h = 0          % the MEX's handle id (0: closed)
  end

  methods
    function c = Client(endpoint, varargin)
      if nargin < 1 || isempty(endpoint)
        endpoint = getenv('LUGRE_SERVER');
      end
      if isempty(endpoint)
        endpoint = 'tcp://127.0.0.1:5555';
      end
      opts = lugre.Client.options(varargin, {'server_key', 'key', 'timeout_ms', 'retries', ...
                                             'first_timeout_ms', 'first_retries', 'name'});
      c.endpoint = char(endpoint);
      c.h = lugre_mex('client_new', c.endpoint, opts);
    end

    function delete(c)
      % Closes the connection when the last reference to c goes.
      c.close();
    end

    function close(c)
      % Closes the connection now; later calls raise lugre:CLOSED. Twice is no error.
      if c.h
        lugre_mex('client_close', c.h);
        c.h = 0;
      end
    end

    function info = hello(c)
      % The daemon's protocol version, name, stream endpoint and limits.
      info = lugre_mex('hello', c.h);
    end

    function info = create(c, preset, params, varargin)
      % info = c.create(preset, params, name, value, ...): a new session.
      %   preset  'paper-fig4' by default ('' : the daemon's default)
      %   params  a struct of parameter overrides: struct('sigma2', 0.4, 'law', 'dahl')
      %   options dt, method ('bdf', 'dopri5', 'dirk', 'rk4'), rtol, atol, max_step,
      %           fixed_step, max_internal_steps, mode ('lockstep' or 'realtime'),
      %           realtime_factor, stream (true: publish the trace), decimation,
      %           batch_samples, ring_capacity, label, shared, idle_timeout_s
      %           (0 or absent: the daemon's default)
      % Returns the SessionInfo as a struct: id, label, preset, step_index, t, dt, ...
      if nargin < 2
        preset = 'paper-fig4';
      end
      if nargin < 3
        params = struct();
      end
      opts = lugre.Client.options(varargin, {'dt', 'method', 'rtol', 'atol', 'max_step', ...
          'fixed_step', 'max_internal_steps', 'mode', 'realtime_factor', 'stream', ...
          'decimation', 'batch_samples', 'ring_capacity', 'label', 'shared', 'idle_timeout_s'});
      info = lugre_mex('create', c.h, char(preset), params, opts);
    end

    function r = step(c, id, expected_step, count, vp, u)
      % r = c.step(id, expected_step, count[, vp, u]): count steps of dt from the step
      % index expected_step (the previous reply's step_index: a retry never steps twice, a
      % stale index is lugre:FAILED_PRECONDITION). With vp (and u, default 0) the inputs
      % apply before the first of these steps. Returns step_index, t, x, v, z, l, F, vp, u,
      % spring, zdot, accel, config_version, events, events_dropped and metrics.
      if nargin < 4
        count = 1;
      end
      if nargin < 5
        r = lugre_mex('step', c.h, id, expected_step, count);
      else
        if nargin < 6
          u = 0;
        end
        r = lugre_mex('step', c.h, id, expected_step, count, vp, u);
      end
    end

    function r = configure(c, id, params)
      % r = c.configure(id, params): patches parameters (a struct), all or nothing, from
      % the next step on. Returns config_version and effective_step. An unknown name is
      % lugre:NOT_FOUND, a value out of range lugre:INVALID_ARGUMENT.
      r = lugre_mex('configure', c.h, id, params);
    end

    function effective_step = set_inputs(c, id, vp, u)
      % Sets the inputs (vp, u; u default 0) from the next step on; returns that step.
      if nargin < 4
        u = 0;
      end
      effective_step = lugre_mex('set_inputs', c.h, id, vp, u);
    end

    function g = get(c, id)
      % A session's info, params (every field of the parameter table), inputs, state,
      % outputs, metrics, counters and solver.
      g = lugre_mex('get', c.h, id);
    end

    function s = list(c)
      % Every session the daemon has (with CURVE: that this key may see), a struct array.
      s = lugre_mex('list', c.h);
    end

    function info = reset(c, id)
      % Back to t = 0 with the preset's initial state and inputs; the parameters stay.
      info = lugre_mex('reset', c.h, id);
    end

    function destroy(c, id)
      % Destroys a session.
      lugre_mex('destroy', c.h, id);
    end

    function snap = snapshot(c, id)
      % The session's whole state: snap.data (uint8, opaque) and snap.step_index.
      snap = lugre_mex('snapshot', c.h, id);
    end

    function info = restore(c, snap, into, label)
      % info = c.restore(snap[, into, label]): a snapshot (the struct snapshot returned, or
      % its data) back into session into (overwritten), or with into = 0 (the default) into
      % a new session labelled label. It continues exactly where the snapshot was taken.
      if isstruct(snap)
        snap = snap.data;
      end
      if nargin < 3
        into = 0;
      end
      if nargin < 4
        label = '';
      end
      info = lugre_mex('restore', c.h, snap, into, char(label));
    end

    function info = fork(c, id, label)
      % A new session from the session's current state (snapshot, then restore).
      if nargin < 3
        label = '';
      end
      info = lugre_mex('fork', c.h, id, char(label));
    end

    function tr = read_trace(c, id, from_seq, max_samples)
      % tr = c.read_trace(id[, from_seq, max_samples]): the samples kept in the session's
      % ring from from_seq (default 0), at most max_samples (0, the default: the daemon's
      % max_samples_per_batch). Column vectors seq, t, x, v, z, l, F, vp, u; first_seq,
      % lost (requested samples no longer in the ring), oldest_seq, next_seq, events.
      if nargin < 3
        from_seq = 0;
      end
      if nargin < 4
        max_samples = 0;
      end
      tr = lugre_mex('read_trace', c.h, id, from_seq, max_samples);
    end

    function r = run(c, id, t_until)
      % Starts the session advancing on its own to simulated time t_until [s] (the reply
      % comes at once: target_step, target_t); Step is lugre:FAILED_PRECONDITION meanwhile.
      r = lugre_mex('run', c.h, id, t_until);
    end

    function stop(c, id)
      % Stops a run, or pauses a real-time session.
      lugre_mex('stop', c.h, id);
    end

    function s = stats(c)
      % The daemon's counters: sessions, requests, steps, errors, uptime_s, ...
      s = lugre_mex('stats', c.h);
    end

    function k = counters(c)
      % What this connection did: requests, attempts, retries, reconnects, timeouts; and
      % handles, the clients and subscribers the MEX holds open (for tests).
      k = lugre_mex('counters', c.h);
    end
  end

  methods (Static, Hidden)
    function s = options(args, allowed)
      % Name-value pairs as a struct, each name one of allowed (else lugre:INVALID_ARGUMENT).
      s = struct();
      if mod(numel(args), 2)
        error('lugre:INVALID_ARGUMENT', 'options come in name, value pairs');
      end
      for i = 1:2:numel(args)
        name = args{i};
        if ~ischar(name) && ~(isa(name, 'string') && isscalar(name))
          error('lugre:INVALID_ARGUMENT', 'option %d: want a name', (i + 1) / 2);
        end
        name = char(name);
        if ~any(strcmp(name, allowed))
          error('lugre:INVALID_ARGUMENT', 'unknown option ''%s'' (want one of: %s)', name, ...
                strjoin(allowed, ', '));
        end
        v = args{i + 1};
        if isa(v, 'string')
          v = char(v);
        end
        s.(name) = v;
      end
    end
  end
end
