<?xml version="1.0" encoding="UTF-8"?>
<!-- Permissions of the scorer role (OMG DDS Security 1.1): work in, scores out: the only writer of scores (and of its own liveliness on scorers).
     A template: make-test-credentials.sh fills in the subject (the identity certificate's
     subject, RFC 2253: no spaces after the commas) and the validity dates, then signs
     it with the permissions CA. Everything not allowed here is denied. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="mapalign_scorer">
      <subject_name>@SUBJECT@</subject_name>
      <validity>
        <not_before>@NOT_BEFORE@</not_before>
        <not_after>@NOT_AFTER@</not_after>
      </validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>230</max></id_range></domains>
        <publish>
          <topics>
            <topic>mapalign/scores</topic>
            <topic>mapalign/scorers</topic>
            <topic>mapalign/status</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>mapalign/arrangements</topic>
            <topic>mapalign/work</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
