# tools: the skewmag command-line tool (issue 3)
