<?xml version="1.0" encoding="UTF-8"?>
<!-- Permissions of the coordinator role (OMG DDS Security 1.1): plans the jobs: the only writer of work and results.
     A template: make-test-credentials.sh fills in the subject (the identity certificate's
     subject, RFC 2253: no spaces after the commas) and the validity dates, then signs
     it with the permissions CA. Everything not allowed here is denied. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="mapalign_coordinator">
      <subject_name>@SUBJECT@</subject_name>
      <validity>
        <not_before>@NOT_BEFORE@</not_before>
        <not_after>@NOT_AFTER@</not_after>
      </validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>230</max></id_range></domains>
        <publish>
          <topics>
            <topic>mapalign/work</topic>
            <topic>mapalign/results</topic>
            <topic>mapalign/status</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>mapalign/requests</topic>
            <topic>mapalign/arrangements</topic>
            <topic>mapalign/hypotheses</topic>
            <topic>mapalign/scores</topic>
            <topic>mapalign/scorers</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
