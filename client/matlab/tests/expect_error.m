function e = expect_error(fn, id, pattern)
% EXPECT_ERROR  Calls fn (no arguments) and checks that it raises the error id; with pattern,
% that the message matches it (regexp). Returns the error.
  try
    fn();
  catch e
    assert(strcmp(e.identifier, id), 'wanted %s, got %s: %s', id, e.identifier, e.message);
    if nargin > 2
      assert(~isempty(regexp(e.message, pattern, 'once')), ...
             '%s: message "%s" does not match "%s"', id, e.message, pattern);
    end
    return;
  end
  error('test:no_error', 'no error raised (wanted %s)', id);
end
