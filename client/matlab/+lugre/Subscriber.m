classdef Subscriber < handle
  % lugre.Subscriber: a session's trace as the daemon streams it, for live plots.
  %
  %   s = lugre.Subscriber(endpoint, id)      % endpoint: the daemon's REQUEST endpoint
  %   r = s.read(timeout_ms)                  % the samples since the last read
  %
  % The subscriber asks the daemon (Hello) where its stream is, subscribes to session id and
  % keeps a connection of its own for ReadTrace: a gap in the stream (a late start, messages
  % the publisher dropped) is filled from the session's ring, as liblugre-client does, so the
  % samples come in order, each once, from the session's first one. r holds column vectors
  % seq, t, x, v, z, l, F, vp, u and lost (samples of gaps no longer in the ring).
  %
  % The session must be created with 'stream', true. Options (name, value): stream (the PUB
  % endpoint, instead of the one Hello names), from_seq (the first sample wanted, default 0),
  % and those of lugre.Client (server_key, key, timeout_ms, retries, ...). endpoint '' or
  % absent: $LUGRE_SERVER, else tcp://127.0.0.1:5555.

  properties (SetAccess = private)
    endpoint = ''    % the request endpoint
    session_id = 0   % the session followed
  end

  properties (Access = private)
    h = 0
  end

  methods
    function s = Subscriber(endpoint, id, varargin)
      if nargin < 2
        error('lugre:INVALID_ARGUMENT', 'lugre.Subscriber(endpoint, id): the session id is needed');
      end
      if isempty(endpoint)
        endpoint = getenv('LUGRE_SERVER');
      end
      if isempty(endpoint)
        endpoint = 'tcp://127.0.0.1:5555';
      end
      opts = lugre.Client.options(varargin, {'stream', 'from_seq', 'server_key', 'key', ...
          'timeout_ms', 'retries', 'first_timeout_ms', 'first_retries', 'name'});
      s.endpoint = char(endpoint);
      s.session_id = id;
      s.h = lugre_mex('sub_new', s.endpoint, id, opts);
    end

    function delete(s)
      s.close();
    end

    function close(s)
      % Closes the subscriber now; later reads raise lugre:CLOSED.
      if s.h
        lugre_mex('sub_close', s.h);
        s.h = 0;
      end
    end

    function r = read(s, timeout_ms)
      % r = s.read(timeout_ms): waits up to timeout_ms (default 0) for the stream, takes
      % every message queued, and returns the samples delivered since the last read.
      if nargin < 2
        timeout_ms = 0;
      end
      r = lugre_mex('sub_read', s.h, timeout_ms, false);
    end

    function r = catch_up(s)
      % As read, then reads the session's ring to its end: the samples the stream has not
      % brought yet (the daemon publishes in batches), e.g. after a session's last step.
      r = lugre_mex('sub_read', s.h, 0, true);
    end

    function st = stats(s)
      % The subscriber's counters: batches, delivered, gaps, filled, lost, duplicates, ...
      st = lugre_mex('sub_stats', s.h);
    end
  end
end
